"""Analysis of run logs: the report's metrics (section 5.2.1) computed from the events alone,
and SQL over many runs: ingest into DuckDB, read-only queries, Parquet export.

The SQL names are imported on first use, so `spice metrics` does not load DuckDB and pandas.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from spice.analysis._result import CarrierCounts, Metrics
from spice.analysis.metrics import (
    TOPICS,
    MetricsState,
    compute_metrics,
    metrics_of_log,
    metrics_of_reader,
)

if TYPE_CHECKING:
    from spice.analysis.database import DatabaseError, connect_for_queries
    from spice.analysis.export import export_parquet
    from spice.analysis.ingest import IngestReport, ingest_runs
    from spice.analysis.query import Result, run_query
    from spice.analysis.schema import event_tables, table_name

__all__ = [
    "TOPICS",
    "CarrierCounts",
    "DatabaseError",
    "IngestReport",
    "Metrics",
    "MetricsState",
    "Result",
    "compute_metrics",
    "connect_for_queries",
    "event_tables",
    "export_parquet",
    "ingest_runs",
    "metrics_of_log",
    "metrics_of_reader",
    "run_query",
    "table_name",
]

_LAZY = {
    "DatabaseError": "spice.analysis.database",
    "connect_for_queries": "spice.analysis.database",
    "export_parquet": "spice.analysis.export",
    "IngestReport": "spice.analysis.ingest",
    "ingest_runs": "spice.analysis.ingest",
    "Result": "spice.analysis.query",
    "run_query": "spice.analysis.query",
    "event_tables": "spice.analysis.schema",
    "table_name": "spice.analysis.schema",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
