"""SPICE in a notebook: a run log and a runs database as pandas DataFrames.

    import spice
    run = spice.open("runs/stap-5.mcap")
    run.topics                  # {topic: messages}, as `spice info` lists them
    poses = run.events("/fleet/pose")
    run.metrics(), run.state(120.0), run.replay()
    db = spice.connect("runs.duckdb")
    db.sql("SELECT * FROM run_metrics")

`import spice` loads this package on first use of one of its names
(`spice.__getattr__`), so the command line and the runtime never pay for pandas.
docs/notebook.md is the worked example.
"""

from spice.notebook._database import Database, connect
from spice.notebook._frames import frame_columns, frame_of
from spice.notebook._run import ReplayCheck, Run, open

__all__ = ["Database", "ReplayCheck", "Run", "connect", "frame_columns", "frame_of", "open"]
