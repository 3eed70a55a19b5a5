"""Calibration: fit a run profile's free values to a target (`spice calibrate`).

A calibration file (`spec`) names the starting profile, the values to fit
and their bounds, the campaign every candidate runs and the target: a
reference's error tables and findings (`paper`), or a folder of imported
real runs. `loss` says how far a campaign is from the target; `search` runs
the optimiser, each candidate a campaign with the same seeds, resumably.
"""

from spice.calibrate.loss import Loss, groups_of, loss_against_reference, loss_against_runs
from spice.calibrate.search import CalibrationResult, Evaluation, calibrate, candidate_id
from spice.calibrate.spec import HELD_OUT, Calibration, Parameter, load_calibration

__all__ = [
    "HELD_OUT",
    "Calibration",
    "CalibrationResult",
    "Evaluation",
    "Loss",
    "Parameter",
    "calibrate",
    "candidate_id",
    "groups_of",
    "load_calibration",
    "loss_against_reference",
    "loss_against_runs",
]
