-- The report's metrics (section 5.2.1) per run, in SQL: a second, independent
-- implementation of the contract in the docstring of spice.analysis.metrics, tested to
-- agree with `spice metrics --json` (tests/analysis/test_run_metrics.py).
--
--   run_window(last_s)       one row per run: [start_ns, end_ns] of its last `last_s` seconds
--   run_metrics_over(last_s) one row per run: the eight metrics over run_window(last_s)
--   run_metrics              run_metrics_over(600), the report's last 10 minutes
--
-- last_s is seconds; NULL or 0 means the whole run (as `spice metrics --last 0`). For
-- example: SELECT * FROM run_metrics_over(300); SELECT * FROM run_metrics_over(NULL).

-- The window ends at the first RunEnded (else the last message of the log: a crashed run)
-- and starts last_s before, or at the first message if the run is shorter.
CREATE OR REPLACE MACRO run_window(last_s) AS TABLE
SELECT
    run_id,
    least(
        CASE
            WHEN last_s IS NULL OR last_s::DOUBLE = 0 OR isinf(last_s::DOUBLE) THEN first_ns
            WHEN NOT last_s::DOUBLE > 0 OR isnan(last_s::DOUBLE) THEN error(
                'run_window: last_s must be seconds above 0, or 0 or NULL for the whole run')
            ELSE greatest(first_ns, end_ns - round(last_s::DOUBLE * 1e9)::BIGINT)
        END,
        end_ns
    ) AS start_ns,
    end_ns
FROM run_bounds;

CREATE OR REPLACE MACRO run_metrics_over(last_s) AS TABLE
WITH
w AS (SELECT * FROM run_window(last_s)),
tasks AS (
    SELECT t.run_id, count(*) AS n, sum(t.task_ns) AS ns, count(t.task_ns) AS timed
    FROM task_times AS t JOIN w USING (run_id)
    WHERE t.t_ns BETWEEN w.start_ns AND w.end_ns
    GROUP BY t.run_id
),
cyc AS (
    SELECT c.run_id, count(*) AS n, sum(c.cycle_ns) AS ns
    FROM cycles AS c JOIN w USING (run_id)
    WHERE c.t_ns BETWEEN w.start_ns AND w.end_ns
    GROUP BY c.run_id
),
enq AS (
    -- an interval counts where it ends
    SELECT e.run_id, count(*) AS n, sum(e.enqueued_ns) AS ns
    FROM enqueued AS e JOIN w USING (run_id)
    WHERE e.t_ns BETWEEN w.start_ns AND w.end_ns
    GROUP BY e.run_id
),
per_workstation AS (
    SELECT
        o.run_id,
        o.workstation,
        100.0::DOUBLE * sum(
            CASE WHEN o.busy
                THEN greatest(0, least(o.end_ns, w.end_ns) - greatest(o.start_ns, w.start_ns))
                ELSE 0
            END
        ) / (w.end_ns - w.start_ns) AS pct
    FROM occupancy AS o JOIN w USING (run_id)
    WHERE w.end_ns > w.start_ns
    GROUP BY o.run_id, o.workstation, w.start_ns, w.end_ns
),
-- Summed in workstation order, as the Python fold does: avg() adds in whatever order
-- DuckDB's threads finish, which changed the last bit from one query to the next.
occ AS (
    SELECT run_id, list_sum(list(pct ORDER BY workstation)) / count(*) AS pct
    FROM per_workstation
    GROUP BY run_id
),
con AS (
    SELECT c.run_id, count(*) AS n
    FROM sim_contact AS c JOIN w USING (run_id)
    WHERE c.t_ns BETWEEN w.start_ns AND w.end_ns
    GROUP BY c.run_id
),
err AS (
    SELECT e.run_id, count(*) AS n
    FROM errors AS e JOIN w USING (run_id)
    WHERE e.t_ns BETWEEN w.start_ns AND w.end_ns
    GROUP BY e.run_id
),
ab AS (
    SELECT a.run_id, count(*) AS n
    FROM production_task_aborted AS a JOIN w USING (run_id)
    WHERE a.t_ns BETWEEN w.start_ns AND w.end_ns
    GROUP BY a.run_id
)
SELECT
    w.run_id,
    coalesce(tasks.n, 0) AS tasks_completed,
    -- sums of exact integer ns divided once, as the Python fold does
    tasks.ns / (nullif(tasks.timed, 0) * 1e9) AS mean_task_time_s,
    cyc.ns / (cyc.n * 1e9) AS mean_cycle_time_s,
    occ.pct AS mean_occupancy_pct,
    enq.ns / (enq.n * 1e9) AS mean_enqueued_time_s,
    coalesce(con.n, 0) AS contacts,
    coalesce(err.n, 0) AS errors,
    coalesce(ab.n, 0) AS tasks_aborted
FROM w
LEFT JOIN tasks USING (run_id)
LEFT JOIN cyc USING (run_id)
LEFT JOIN occ USING (run_id)
LEFT JOIN enq USING (run_id)
LEFT JOIN con USING (run_id)
LEFT JOIN err USING (run_id)
LEFT JOIN ab USING (run_id)
ORDER BY w.run_id;

CREATE OR REPLACE VIEW run_metrics AS SELECT * FROM run_metrics_over(600);
