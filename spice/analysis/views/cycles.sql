-- cycles: one row per exit arrival (CarrierArrived at = 'exit') that has a CarrierCalled of
-- the same carrier and workstation before it in log order; the cycle runs from the latest
-- such call (the carrier leaves its queue point) to the exit (report 5.2.1).
CREATE OR REPLACE VIEW cycles AS
SELECT
    x.run_id,
    x.seq,
    x.t_ns,
    x.carrier,
    x.workstation,
    c.t_ns AS called_ns,
    x.t_ns - c.t_ns AS cycle_ns,
    (x.t_ns - c.t_ns) / 1e9 AS cycle_s
FROM production_carrier_arrived AS x
ASOF JOIN production_carrier_called AS c
    ON c.run_id = x.run_id AND c.carrier = x.carrier AND c.workstation = x.workstation
    AND x.seq > c.seq
WHERE x.at = 'exit';
