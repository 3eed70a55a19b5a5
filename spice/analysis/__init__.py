"""Analysis of run logs: the report's metrics (section 5.2.1) computed from the events alone."""

from spice.analysis._result import CarrierCounts, Metrics
from spice.analysis.metrics import (
    TOPICS,
    MetricsState,
    compute_metrics,
    metrics_of_log,
    metrics_of_reader,
)

__all__ = [
    "TOPICS",
    "CarrierCounts",
    "Metrics",
    "MetricsState",
    "compute_metrics",
    "metrics_of_log",
    "metrics_of_reader",
]
