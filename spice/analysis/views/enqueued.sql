-- enqueued: one row per ENQUEUED interval that ended: from a StateChanged to ENQUEUED until
-- the next StateChanged of the same source (log order), whatever its states. Intervals
-- still open at the end of the log are left out.
CREATE OR REPLACE VIEW enqueued AS
SELECT run_id, seq, carrier, start_ns, end_ns AS t_ns, end_ns - start_ns AS enqueued_ns,
       (end_ns - start_ns) / 1e9 AS enqueued_s, next_state
FROM (
    SELECT
        run_id,
        seq,
        source AS carrier,
        new,
        t_ns AS start_ns,
        lead(t_ns) OVER w AS end_ns,
        lead(new) OVER w AS next_state
    FROM fleet_state_changed
    WINDOW w AS (PARTITION BY run_id, source ORDER BY seq)
)
WHERE new = 'ENQUEUED' AND end_ns IS NOT NULL;
