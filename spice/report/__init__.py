"""Figures of runs: floor plots of traces, plans and states, drawn from the log alone.

`plot_run` returns a matplotlib `Figure` on the Agg canvas (no pyplot state);
`save_plot` writes it as PNG, SVG or PDF by the file's extension;
`render_run` animates a span of the run as a GIF or an MP4.
`read_traces` and `read_snapshot` are what the plot reads from the log:
each carrier's poses over a span, and the floor at one instant.
`spice.report.stats` holds the statistics of section 5.2.1 and appendix A.
"""

from spice.report._runview import (
    CarrierAt,
    Snapshot,
    Trace,
    read_header,
    read_snapshot,
    read_traces,
    resolve_scenario,
)
from spice.report.floorplot import (
    FIGSIZE,
    FORMATS,
    carrier_colours,
    draw_snapshot,
    draw_traces,
    plot_format,
    plot_run,
    save_plot,
)
from spice.report.render import Rendered, render_run
from spice.report.stats import (
    Assumptions,
    BoxStats,
    OmnibusResult,
    PairResult,
    assumptions,
    boxplot_stats,
    compare_many,
    compare_two,
    finding,
    holm,
)

__all__ = [
    "FIGSIZE",
    "FORMATS",
    "Assumptions",
    "BoxStats",
    "CarrierAt",
    "OmnibusResult",
    "PairResult",
    "Rendered",
    "Snapshot",
    "Trace",
    "assumptions",
    "boxplot_stats",
    "carrier_colours",
    "compare_many",
    "compare_two",
    "draw_snapshot",
    "draw_traces",
    "finding",
    "holm",
    "plot_format",
    "plot_run",
    "read_header",
    "read_snapshot",
    "read_traces",
    "render_run",
    "resolve_scenario",
    "save_plot",
]
