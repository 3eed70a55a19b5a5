-- contacts: every Contact with where it happened: the latest pose of carrier `a` at or
-- before the contact (log order); x and y are NULL if `a` has no pose before it.
CREATE OR REPLACE VIEW contacts AS
SELECT
    c.run_id,
    c.seq,
    c.t_ns,
    c.a,
    c.b,
    c.relative_speed,
    c.a_can_escape,
    c.b_can_escape,
    p.x,
    p.y
FROM sim_contact AS c
ASOF LEFT JOIN fleet_pose AS p
    ON p.run_id = c.run_id AND p.carrier = c.a AND c.seq > p.seq;
