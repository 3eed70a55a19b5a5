"""The protocol the runs followed, as they record it: what a reader needs to run them again.

Report 5.1.1 describes its protocol in words; SPICE's runs record theirs. Per
run the database holds its `RunConfig` (`runs.config`, the same JSON as
`RunStarted.config`), its seed, which sources were its inputs (`runs.inputs`),
the run profile it was made with (`runs.profile`, every value), when each
carrier was switched on (`CarrierJoined`), how the run ended
(`RunEnded.detail`), each rescue by the operator and each scheduled fault
(`FaultInjected`), and the versions it was made with (`RunStarted.versions`).
`read_setups` reads those; `protocol` folds them, with the run groups, the
metrics window and the operator's rules (`spice.fleets.operator`, per
strategy whether it rescues: the registry), into report.json's `protocol`.
A fact a database does not have (an older one, a run without events of a
kind) is None, never guessed.
"""

from __future__ import annotations

import dataclasses
import json
import statistics
from collections.abc import Sequence
from typing import Any

import duckdb

from spice.fleets.operator import CLEAR_DISTANCE, LIFT_MIN, STUCK_NS
from spice.kernel.strategies import strategy, strategy_names
from spice.report.document_data import Dataset, Level, Run, level_key

__all__ = ["SEED_RULE", "protocol", "read_setups", "with_setups"]

#: How `spice campaign` derives each run's seed (`spice.campaign.plan.run_seed`).
SEED_RULE = (
    "spice campaign derives each run's seed from the campaign file's base_seed, the run's "
    "own factor levels and its repetition number: the first 8 bytes of the SHA-256 of the "
    'canonical JSON {"base_seed": ..., "levels": {...}, "rep": ...}, modulo 2^31 '
    "(spice.campaign.plan.run_seed), so adding a level or a repetition leaves every other "
    "run's seed, and log, as it was. The database holds each run's seed, not the base seed: "
    "the campaign file has that."
)

_S = 1e9

# One query per fact; a table missing from an older database gives no rows.
_QUERIES = {
    "switched_on": "SELECT run_id, count(*), max(t_ns) FROM fleet_carrier_joined GROUP BY run_id",
    "ended": "SELECT run_id, min_by(detail, seq) FROM run_ended GROUP BY run_id",
    "rescues": "SELECT run_id, count(*) FROM faults_injected "
    "WHERE kind = 'moved_clear' AND source = 'operator' GROUP BY run_id",
    "faults": "SELECT run_id, count(*) FROM faults_injected WHERE source = 'faults' "
    "GROUP BY run_id",
    "versions": "SELECT run_id, min_by(versions, seq)::JSON::VARCHAR FROM run_started "
    "GROUP BY run_id",
    "inputs": "SELECT run_id, inputs FROM runs",
    "carriers": "SELECT run_id, carriers FROM runs",
    "profile": "SELECT run_id, profile FROM runs",
}


def read_setups(con: Any) -> dict[str, dict[str, Any]]:
    """Per run id: carriers switched on and when the last was, the run's end, rescues,
    faults, versions and inputs, from an open runs database."""
    tables = {row[0] for row in con.execute("SELECT table_name FROM duckdb_tables()").fetchall()}
    out: dict[str, dict[str, Any]] = {}
    for fact, sql in _QUERIES.items():
        table = sql.split(" FROM ", 1)[1].split()[0]
        if table not in tables:
            continue
        try:
            rows = con.execute(sql).fetchall()
        except duckdb.Error:  # an older schema without the column: the fact is unknown
            continue
        for run_id, *values in rows:
            setup = out.setdefault(run_id, {})
            if fact == "switched_on":
                setup["carriers_switched_on"] = int(values[0])
                setup["last_switched_on_s"] = values[1] / _S
            elif fact == "versions":
                found = json.loads(values[0]) if values[0] else []
                setup["versions"] = {v["name"]: v["version"] for v in found}
            elif fact == "inputs":
                setup["inputs"] = None if values[0] is None else list(values[0])
            elif fact == "carriers":
                setup["carriers"] = None if values[0] is None else int(values[0])
            elif fact == "profile":
                setup["profile"] = None if values[0] is None else json.loads(values[0])
            else:
                setup[fact] = values[0] if fact == "ended" else int(values[0])
    for setup in out.values():  # counts of events a run did not have are zeros, not unknowns
        if "switched_on" in tables:
            setup.setdefault("carriers_switched_on", 0)
        setup.setdefault("rescues", 0)
        setup.setdefault("faults", 0)
    return out


def with_setups(data: Dataset, setups: dict[str, dict[str, Any]]) -> Dataset:
    """`data` with each run's setup (`read_setups`) attached."""
    runs = [dataclasses.replace(r, setup=setups.get(r.run_id, {})) for r in data.runs]
    return dataclasses.replace(data, runs=runs)


def protocol(data: Dataset) -> dict[str, Any]:
    """report.json's `protocol`: groups, seeds, durations, window, start and operator."""
    names = [f.name for f in data.factors]
    groups: dict[tuple[Level, ...], list[Run]] = {}
    for run in data.runs:
        groups.setdefault(tuple(run.levels[n] for n in names), []).append(run)
    rows = []
    for key in sorted(groups, key=lambda k: tuple(level_key(v) for v in k)):
        runs = groups[key]
        rows.append(
            {
                "levels": dict(zip(names, key, strict=True)),
                "runs": len(runs),
                "seeds": [r.seed for r in runs],
                "rescues": _total(r.setup.get("rescues") for r in runs),
                "faults": _total(r.setup.get("faults") for r in runs),
                "last_switched_on_s": _spread(r.setup.get("last_switched_on_s") for r in runs),
            }
        )
    seeds = [r.seed for r in data.runs if r.seed is not None]
    sizes = [len(g) for g in groups.values()]
    return {
        "groups": rows,
        "runs_per_group": {"min": min(sizes), "max": max(sizes)},
        "seeds": {
            "recorded": len(seeds),
            "distinct": len(set(seeds)),
            "rule": SEED_RULE,
        },
        "settings": _settings(data.runs),
        "start": _start(data.runs),
        "operator": _operator(data.runs),
        "profiles": _profiles(data.runs),
        "inputs": sorted(
            {", ".join(r.setup["inputs"]) for r in data.runs if r.setup.get("inputs") is not None}
        ),
        "versions": sorted(
            {f"{k} {v}" for r in data.runs for k, v in r.setup.get("versions", {}).items()}
        ),
    }


def _settings(runs: Sequence[Run]) -> dict[str, list[Any]]:
    """Each `RunConfig` field with its values over the runs (seeds apart: per group)."""
    values: dict[str, set[Any]] = {}
    for run in runs:
        try:
            config = json.loads(run.config) if run.config else {}
        except ValueError:
            config = {}
        for key, value in config.items():
            if key != "seed" and not isinstance(value, dict | list):
                values.setdefault(key, set()).add(value)
    return {k: sorted(v, key=level_key) for k, v in sorted(values.items())}


def _profiles(runs: Sequence[Run]) -> dict[str, Any]:
    """Each distinct run profile (its name and every value, by dotted key) and how many
    runs it made; the runs whose log records none are counted apart."""
    made: dict[str, dict[str, Any]] = {}
    unrecorded = 0
    for run in runs:
        profile = run.setup.get("profile")
        if not isinstance(profile, dict):
            unrecorded += 1
            continue
        values = {
            f"{section}.{key}": value
            for section, table in sorted(profile.items())
            if isinstance(table, dict)
            for key, value in sorted(table.items())
        }
        name = str(profile.get("name", ""))
        key = json.dumps([name, values], sort_keys=True)
        entry = made.setdefault(key, {"name": name, "runs": 0, "values": values})
        entry["runs"] += 1
    listed = sorted(made.values(), key=lambda p: (p["name"], json.dumps(p["values"])))
    return {"made": listed, "unrecorded": unrecorded}


def _start(runs: Sequence[Run]) -> dict[str, Any]:
    """When the carriers were switched on, and whether all were."""
    known = [r for r in runs if "carriers_switched_on" in r.setup]
    short = [
        r.run_id for r in known if r.setup["carriers_switched_on"] < (r.setup.get("carriers") or 0)
    ]
    return {
        "runs_with_record": len(known),
        "all_switched_on": len(known) - len(short),
        "not_all_switched_on": short,
        "last_switched_on_s": _spread(r.setup.get("last_switched_on_s") for r in known),
        "clear_distance_m": CLEAR_DISTANCE,
        "ended": sorted({str(r.setup["ended"]) for r in runs if r.setup.get("ended")}),
    }


def _operator(runs: Sequence[Run]) -> dict[str, Any]:
    """The operator's rescue rule and, per strategy, whether it rescued (the registry)."""
    names = sorted({r.strategy for r in runs if r.strategy is not None})
    known = set(strategy_names())
    return {
        "stuck_s": STUCK_NS / _S,
        "lift_min_m": LIFT_MIN,
        "rescues": {n: strategy(n).rescues if n in known else None for n in names},
        "lifts": _total(r.setup.get("rescues") for r in runs),
    }


def _total(values: Any) -> int | None:
    """The sum, or None if any run has no record of it."""
    got = list(values)
    return None if not got or any(v is None for v in got) else int(sum(got))


def _spread(values: Any) -> dict[str, float] | None:
    got = [float(v) for v in values if v is not None]
    if not got:
        return None
    return {"min": min(got), "median": statistics.median(got), "max": max(got)}
