-- occupancy: the state intervals of every workstation. The workstations are the agents
-- registered with a kind other than 'carrier' and the sources of state changes from or to
-- a workstation-only state. A workstation is in STARTUP from the first message of the run
-- until its first state change; each state holds until the next change of the same
-- workstation (log order) and the last one until the end of the run (the first RunEnded,
-- else the last message). `busy`: neither READY_FOR_ROBOT nor STARTUP.
CREATE OR REPLACE VIEW run_bounds AS
SELECT
    r.run_id,
    r.first_ns,
    coalesce(e.ended_ns, r.last_ns) AS end_ns
FROM runs AS r
LEFT JOIN (
    SELECT run_id, arg_min(t_ns, seq) AS ended_ns FROM run_ended GROUP BY run_id
) AS e USING (run_id);

CREATE OR REPLACE VIEW workstations AS
SELECT run_id, agent AS workstation FROM fleet_registered WHERE kind <> 'carrier'
UNION
SELECT run_id, source FROM fleet_state_changed
WHERE old IN ('READY_FOR_ROBOT', 'ROBOT_ENTERING', 'ROBOT_EXITING')
   OR new IN ('READY_FOR_ROBOT', 'ROBOT_ENTERING', 'ROBOT_EXITING');

CREATE OR REPLACE VIEW occupancy AS
WITH changes AS (
    SELECT w.run_id, w.workstation, -1 AS seq, b.first_ns AS start_ns, 'STARTUP' AS state
    FROM workstations AS w JOIN run_bounds AS b USING (run_id)
    UNION ALL
    SELECT s.run_id, s.source, s.seq, s.t_ns, s.new
    FROM fleet_state_changed AS s
    JOIN workstations AS w ON w.run_id = s.run_id AND w.workstation = s.source
)
SELECT
    c.run_id,
    c.workstation,
    c.seq,
    c.state,
    c.state NOT IN ('READY_FOR_ROBOT', 'STARTUP') AS busy,
    c.start_ns,
    coalesce(
        lead(c.start_ns) OVER (PARTITION BY c.run_id, c.workstation ORDER BY c.seq),
        greatest(c.start_ns, b.end_ns)
    ) AS end_ns
FROM changes AS c JOIN run_bounds AS b USING (run_id);
