-- errors: every StateChanged into ERROR from another state (ERROR is a carrier state only).
CREATE OR REPLACE VIEW errors AS
SELECT run_id, seq, t_ns, source AS carrier, old, reason
FROM fleet_state_changed
WHERE new = 'ERROR' AND old <> 'ERROR';
