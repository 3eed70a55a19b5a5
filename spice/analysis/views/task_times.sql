-- task_times: one row per TaskCompleted, with the latest TaskAssigned of the same carrier
-- and task id before it in log order (seq), which may lie before any window.
-- A completion without an assignment has NULL times: it counts as completed, not timed
-- (spice.analysis.metrics, "mean_task_time_s").
CREATE OR REPLACE VIEW task_times AS
SELECT
    c.run_id,
    c.seq,
    c.t_ns,
    c.carrier,
    c.task_id,
    c.variant,
    a.t_ns AS assigned_ns,
    c.t_ns - a.t_ns AS task_ns,
    (c.t_ns - a.t_ns) / 1e9 AS task_s
FROM production_task_completed AS c
ASOF LEFT JOIN production_task_assigned AS a
    ON a.run_id = c.run_id AND a.carrier = c.carrier AND a.task_id = c.task_id
    AND c.seq > a.seq;
