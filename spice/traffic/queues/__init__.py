"""Queue points, report 3.5 and 4.5: static points, or points moved by potential fields.

`dynamic` holds each workstation's field (`QueueField`, `QueueFloor`), built
from `static` (walls, gantries, the entry's pull), `potentials` and `traffic`
(carriers and their paths) and stepped by `step`; `params` are the gains a
scenario sets; `component.DynamicQueues` runs them in the live system.
"""

from spice.traffic.queues.dynamic import QueueField, QueueFloor, queue_fields, scenario_queue_floor
from spice.traffic.queues.params import QueueFieldParams

__all__ = ["QueueField", "QueueFieldParams", "QueueFloor", "queue_fields", "scenario_queue_floor"]
