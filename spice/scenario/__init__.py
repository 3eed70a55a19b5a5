"""Scenario files: the floor, the workstations, the carriers and their start pose.

A scenario is a TOML file (read with `tomllib`)::

    name = "lab"
    floor = "../maps/a4_lab.yaml"        # map_server YAML, relative to this file

    [carriers]
    count = 5                            # ids polybot01 .. polybot05
    prefix = "polybot"                   # optional, this is the default

    [start]                              # shared start pose, metres and radians
    x = 4.25
    y = 1.25
    theta = 1.5707963267948966

    [processing]                         # optional, seconds per workstation type
    drill = 8.0                          # types left out take 5 s (report 3.3.2)

    [[workstations]]
    id = "lid_cell"
    type = "lid"                         # back_cover, drill, fuses or lid
    x = 2.5
    y = 2.5
    heading = 0.0                        # radians; carriers drive through along it
    queue_side = "right"                 # side of the static queue points

    [params]                             # free-form, for the strategies (queue gains ...)

    [[faults]]                           # optional: a carrier loses its link (report 5.2.2)
    carrier = "polybot02"
    at_s = 120.0                         # seconds after the last carrier was switched on
    kind = "disconnect"                  # disconnect or reconnect
    for_s = 8.0                          # optional, with disconnect: back on after this long

Carrier ids are the prefix and a 1-based number zero-padded to two digits (or
more for 100 carriers and up): `polybot01`, `polybot02`, ... Workstations are
kept sorted by id, so iteration order does not depend on the file's order.
Shipped scenarios and their map are package data in `spice/data/` (found next
to this module, so they work from an installed wheel); `fixtures/` is test data.
A fault is injected as an input of the run (`FaultInjected`, source `faults`),
at the first control period at or after its time: replay feeds it back as
recorded, and a counterfactual keeps it. Every mistake raises one ConfigError
line naming the file and the field, e.g.
`lab.toml: workstations[2].type: 'lids' is not a workstation type (...)`.
"""

from spice.scenario.model import (
    DEFAULT_PROCESSING_S,
    FAULT_KINDS,
    WORKSTATION_TYPES,
    Carriers,
    Fault,
    OrderSpec,
    Scenario,
    Workstation,
)
from spice.scenario.reader import load_scenario, shipped_scenarios

__all__ = [
    "DEFAULT_PROCESSING_S",
    "FAULT_KINDS",
    "WORKSTATION_TYPES",
    "Carriers",
    "Fault",
    "OrderSpec",
    "Scenario",
    "Workstation",
    "load_scenario",
    "shipped_scenarios",
]
