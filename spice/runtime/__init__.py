"""Running the live system and reading runs back: assembling, recording, replaying, forking.

- `assemble`: a run's components in tick order, from its config and scenario.
- `simulation`: `spice run`, the live system recorded (`record`: how every log is written).
- `recording`: a log read back (config, inputs, events, the decision digest).
- `replay`, `checking`, `feeds`, `segments`, `history`: `spice replay`, in one sequence or in
  time segments, each process folding the history before its own.
- `resume`: systems rebuilt from a log, to replay it, go on from a time, or see its state.
- `replan`, `replan_real`, `counterfactual`: `spice replan` of simulated and real runs.
- `snapshots`, `state`: `spice state --at T`.
"""
