-- Congestion per floor cell: where the carriers spent their time, where they stood waiting
-- and where they touched, per run and per strategy and carrier count.
--
--   heat_cell_m()                 the side of a cell, 0.25 m
--   heat_samples                  one row per Pose: the span it stands for, speed, state
--   heat_cells_over(last_s)       one row per run and cell used in run_window(last_s)
--   heat_cells                    heat_cells_over(600), the window of run_metrics
--   heat_groups_over(last_s)      one row per strategy, carriers and cell: means per run
--   heat_groups                   heat_groups_over(600)
--
-- A cell is (ix, iy) = (floor(x / 0.25), floor(y / 0.25)), squares anchored at the world
-- origin (not the map's), so every floor and every run share one grid; x0, y0 is its lower
-- left corner. 0.25 m: a PolyBot is 0.44 m across (CARRIER_RADIUS 0.22), so a carrier
-- standing still covers about four cells, and a queue point (static points are 0.5 m or
-- more apart) is told from the aisle beside it; half STAP's 0.5 m grid, so each STAP cell is
-- exactly 2 x 2 of these; the lab's 10 x 8 m is 1280 cells, each still crossed by many
-- samples in a 10-minute run.
--
-- Time: poses come at 10 Hz per carrier (the simulator's rate, as the lab's tf). Each pose
-- stands for the time from it to the same carrier's next pose (log order), the last one
-- until the end of the run (run_bounds.end_ns); clipped to the window. So a run's
-- occupied_s summed over its cells is the sum over carriers of their time from their first
-- pose, within the window.
--
-- Speed: the distance to the carrier's next pose over the time to it, the mean speed over
-- the span the sample stands for; from positions, not the pose's `v`, which a recording
-- leaves 0. The last pose of a carrier has no speed and never counts as waiting.
--
-- Waiting (a congestion map's rule): the carrier is stopped (speed below 0.02 m/s, 2 mm
-- per 0.1 s) while it has a task and is not being processed, i.e. its latest StateChanged
-- (source = the carrier, log order) is one of FIND_WORKSTATION, REGISTER_WORK, ENQUEUED,
-- ENTER_WORKSTATION, EXIT_WORKSTATION. Left out: PROCESSING (standing is the work),
-- READY_FOR_TASK and STARTUP (no task: parked idle is no congestion), ERROR. Standing
-- ENQUEUED at a queue point counts: it is a carrier held up by a busy workstation.
--
-- Contacts: each row of the `contacts` view in the window (t_ns in it, as run_metrics
-- counts them) in the cell of its x, y (carrier a's latest pose); a contact without a
-- pose before it has no cell and is left out.
CREATE OR REPLACE MACRO heat_cell_m() AS 0.25::DOUBLE;

CREATE OR REPLACE VIEW heat_samples AS
WITH spans AS (
    SELECT
        p.run_id,
        p.seq,
        p.t_ns,
        p.carrier,
        p.x,
        p.y,
        lead(p.t_ns) OVER w AS next_ns,
        sqrt((lead(p.x) OVER w - p.x) ** 2 + (lead(p.y) OVER w - p.y) ** 2) AS step_m
    FROM fleet_pose AS p
    WINDOW w AS (PARTITION BY p.run_id, p.carrier ORDER BY p.seq)
)
SELECT
    s.run_id,
    s.seq,
    s.carrier,
    s.t_ns,
    coalesce(s.next_ns, greatest(s.t_ns, b.end_ns)) AS until_ns,
    s.x,
    s.y,
    floor(s.x / heat_cell_m())::INTEGER AS ix,
    floor(s.y / heat_cell_m())::INTEGER AS iy,
    CASE WHEN s.next_ns > s.t_ns THEN s.step_m / ((s.next_ns - s.t_ns) / 1e9) END AS speed,
    c.new AS state,
    coalesce(
        s.next_ns > s.t_ns
            AND s.step_m / ((s.next_ns - s.t_ns) / 1e9) < 0.02
            AND c.new IN (
                'FIND_WORKSTATION', 'REGISTER_WORK', 'ENQUEUED',
                'ENTER_WORKSTATION', 'EXIT_WORKSTATION'
            ),
        false
    ) AS waiting
FROM spans AS s
JOIN run_bounds AS b USING (run_id)
ASOF LEFT JOIN fleet_state_changed AS c
    ON c.run_id = s.run_id AND c.source = s.carrier AND s.seq > c.seq;

CREATE OR REPLACE MACRO heat_cells_over(last_s) AS TABLE
WITH
w AS (SELECT * FROM run_window(last_s)),
poses AS (
    SELECT
        s.run_id,
        s.ix,
        s.iy,
        greatest(0, least(s.until_ns, w.end_ns) - greatest(s.t_ns, w.start_ns)) AS ns,
        s.waiting
    FROM heat_samples AS s JOIN w USING (run_id)
    WHERE s.until_ns > w.start_ns AND s.t_ns < w.end_ns
),
timed AS (
    SELECT
        run_id,
        ix,
        iy,
        sum(ns) AS occupied_ns,
        coalesce(sum(ns) FILTER (WHERE waiting), 0) AS waiting_ns
    FROM poses
    GROUP BY run_id, ix, iy
),
touched AS (
    SELECT
        c.run_id,
        floor(c.x / heat_cell_m())::INTEGER AS ix,
        floor(c.y / heat_cell_m())::INTEGER AS iy,
        count(*) AS contacts
    FROM contacts AS c JOIN w USING (run_id)
    WHERE c.t_ns BETWEEN w.start_ns AND w.end_ns AND c.x IS NOT NULL
    GROUP BY ALL
)
SELECT
    run_id,
    ix,
    iy,
    ix * heat_cell_m() AS x0,
    iy * heat_cell_m() AS y0,
    coalesce(t.occupied_ns, 0)::BIGINT AS occupied_ns,
    coalesce(t.waiting_ns, 0)::BIGINT AS waiting_ns,
    coalesce(t.occupied_ns, 0) / 1e9 AS occupied_s,
    coalesce(t.waiting_ns, 0) / 1e9 AS waiting_s,
    coalesce(c.contacts, 0) AS contacts
FROM timed AS t
FULL OUTER JOIN touched AS c USING (run_id, ix, iy)
ORDER BY run_id, ix, iy;

CREATE OR REPLACE VIEW heat_cells AS SELECT * FROM heat_cells_over(600);

-- Means per run of a group: sums over the group's runs divided by how many runs the group
-- has (from `runs`, so a run that never entered a cell counts there as 0), which makes
-- groups of different sizes comparable.
CREATE OR REPLACE MACRO heat_groups_over(last_s) AS TABLE
WITH groups AS (
    SELECT strategy, carriers, count(*) AS runs FROM runs GROUP BY strategy, carriers
)
SELECT
    r.strategy,
    r.carriers,
    g.runs,
    h.ix,
    h.iy,
    any_value(h.x0) AS x0,
    any_value(h.y0) AS y0,
    -- sums of integer ns, exact in any order, so the same database gives the same bits
    sum(h.occupied_ns) / (g.runs * 1e9) AS occupied_s,
    sum(h.waiting_ns) / (g.runs * 1e9) AS waiting_s,
    sum(h.contacts) / g.runs AS contacts
FROM heat_cells_over(last_s) AS h
JOIN runs AS r USING (run_id)
JOIN groups AS g ON g.strategy IS NOT DISTINCT FROM r.strategy
    AND g.carriers IS NOT DISTINCT FROM r.carriers
GROUP BY r.strategy, r.carriers, g.runs, h.ix, h.iy
ORDER BY r.strategy, r.carriers, h.ix, h.iy;

CREATE OR REPLACE VIEW heat_groups AS SELECT * FROM heat_groups_over(600);
