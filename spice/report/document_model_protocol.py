"""The protocol section's blocks: how the runs were made, drawn from report.json's `protocol`.

Each paragraph sets SPICE's protocol beside the report's (5.1.1): groups of
runs, their length and the metrics window, the staggered start, the operator
who frees stuck carriers, the settings, the seeds and how to run one again.
"""

from __future__ import annotations

import shlex
from typing import Any

from spice.kernel.strategies import strategy, strategy_names
from spice.report.document_blocks import Block, Heading, Paragraph, Table

__all__ = ["protocol_blocks"]

#: `spice run`'s defaults: a setting at its default needs no option to be run again.
_RUN_DEFAULTS = {"allocator": "nearest", "priority": "fixed"}


def _spread(s: dict[str, float] | None, unit: str = "s") -> str:
    if s is None:
        return "not recorded"
    if s["min"] == s["max"]:
        return f"{s['min']:.1f} {unit}"
    median = f" (median {s['median']:.1f})" if "median" in s else ""
    return f"{s['min']:.1f} to {s['max']:.1f} {unit}{median}"


def _count(n: int | None) -> str:
    return "not recorded" if n is None else str(n)


def protocol_blocks(report: dict[str, Any]) -> list[Block]:
    """The protocol's heading, paragraphs and its table of run groups."""
    p = report["protocol"]
    c = report["campaign"]
    out: list[Block] = [Heading("Protocol: how the runs were made", 2)]
    sizes = p["runs_per_group"]
    size = str(sizes["min"]) if sizes["min"] == sizes["max"] else f"{sizes['min']}-{sizes['max']}"
    window = c["window"]
    last = "the whole run" if window["last_s"] is None else f"the last {window['last_s']:g} s"
    durations = ", ".join(f"{d:g} s" for d in c["durations_s"]) or "not recorded"
    out.append(
        Paragraph(
            f"{c['runs']} runs in {len(p['groups'])} groups of {size} runs (the report: 10 runs "
            "of each strategy with 3, 4 and 5 robots). Each ran for its configured duration "
            f"({durations}) after its last carrier was switched on (the report: a 10-minute "
            f"timer started once all robots were running); the metrics are taken over {last} "
            f"of each run ({_spread(window['length_s'])})."
        )
    )
    start = p["start"]
    short = start["not_all_switched_on"]
    out.append(
        Paragraph(
            "Start (report 5.1.1: the robots were started one at a time from one shared "
            "initial position, the next when the last had a plan to enter its first "
            "workstation): the operator switches the carriers on one after another at the "
            "scenario's start pose, the next once the last has registered and every carrier is "
            f"at least {start['clear_distance_m']:g} m from the start pose; the duration is "
            f"timed from the moment the last one is on. {start['all_switched_on']} of "
            f"{start['runs_with_record']} runs with a record had all their carriers switched "
            f"on{': not ' + ', '.join(short) if short else ''}; the last was switched on "
            f"{_spread(start['last_switched_on_s'])} into the run."
            + (f" How the runs ended: {'; '.join(start['ended'])}." if start["ended"] else "")
        )
    )
    out.append(Paragraph(_operator_text(p["operator"], p["groups"])))
    settings = "; ".join(f"{k} {', '.join(map(str, v))}" for k, v in p["settings"].items())
    out.append(
        Paragraph(
            "Settings (each run's RunConfig, as runs.config and RunStarted.config record it): "
            f"{settings or 'not recorded'}. Inputs of the runs (events not decided by the "
            f"system): {'; '.join(p['inputs']) or 'not recorded'}. Made with "
            f"{', '.join(p['versions']) or 'versions not recorded'}."
        )
    )
    seeds = p["seeds"]
    out.append(
        Paragraph(
            f"Seeds: {seeds['recorded']} recorded, {seeds['distinct']} distinct (each group's "
            f"in the table below). {seeds['rule']}"
        )
    )
    example = _example(report)
    if example:
        out.append(Paragraph(f"To run one again: {example}"))
    out.append(_groups_table(report))
    profiles = _profiles_table(p.get("profiles"))
    if profiles is not None:
        out.append(profiles)
    return out


def _operator_text(op: dict[str, Any], groups: list[dict[str, Any]]) -> str:
    rescuing = sorted(k for k, v in op["rescues"].items() if v)
    not_rescuing = sorted(k for k, v in op["rescues"].items() if v is False)
    unknown = sorted(k for k, v in op["rescues"].items() if v is None)
    text = (
        "Operator (report 5.2.2: the testers freed stuck, deadlocked or collided robots by "
        "hand): with "
        + (", ".join(rescuing) or "no strategy of these runs")
        + f", a carrier that has a goal but has stood still for {op['stuck_s']:g} s is lifted "
        f"to the nearest free parking spot at least {op['lift_min_m']:g} m away (logged as a "
        "FaultInjected moved_clear, an input of the run)"
    )
    if not_rescuing:
        text += f"; with {', '.join(not_rescuing)} the operator does not step in"
    if unknown:
        text += f"; {', '.join(unknown)} is not a strategy SPICE knows"
    return text + f". Lifts in all: {_count(op['lifts'])} (per group in the table)."


def _example(report: dict[str, Any]) -> str:
    """A `spice run` command for the first run, from its recorded config."""
    for run in report["runs"]:
        config = run.get("config")
        if not config or "strategy" not in config:
            continue
        if config.get("period_ms", 100) != 100:
            return ""  # `spice run` has no option for it; a campaign file sets it
        args = ["spice", "run", "--scenario", str(config.get("scenario", "lab"))]
        name = str(config["strategy"])
        args += ["--strategy", name]
        own = strategy(name).queues if name in strategy_names() else None
        if config.get("queues") not in (own, None, ""):
            args += ["--queues", str(config["queues"])]
        for key, default in _RUN_DEFAULTS.items():
            if config.get(key, default) not in (default, None):
                args += [f"--{key}", str(config[key])]
        if config.get("carriers") is not None:
            args += ["--carriers", str(config["carriers"])]
        args += ["--duration", f"{config.get('duration_s', 600):g}"]
        args += ["--seed", str(config.get("seed", run.get("seed"))), "-o", "run.mcap"]
        return (
            f"{shlex.join(args)} makes the events of run {run['run_id']} again (a log differs "
            "from another of the same config only in its wall-clock metadata); spice campaign "
            "FILE -o DIR makes the whole campaign from its file."
        )
    return ""


def _profiles_table(profiles: dict[str, Any] | None) -> Table | None:
    """Every value of each run profile the runs were made with (report.json's
    `protocol.profiles`); None if no run recorded one."""
    if not profiles or not profiles["made"]:
        return None
    made = profiles["made"]
    keys = sorted({k for p in made for k in p["values"]})
    rows = [[key, *(_value(p["values"].get(key)) for p in made)] for key in keys]
    header = [["value", *(f"{p['name']} ({p['runs']} runs)" for p in made)]]
    note = "Each run's log records its profile (spice/profiles.py documents each value)."
    if profiles["unrecorded"]:
        note += f" {profiles['unrecorded']} runs record none."
    return Table("Table P.2: the run profiles", header, rows, note=note)


def _value(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "true" if value else "false"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _groups_table(report: dict[str, Any]) -> Table:
    names = [f["name"] for f in report["campaign"]["factors"]]
    rows = []
    for g in report["protocol"]["groups"]:
        seeds = ", ".join("n/a" if s is None else str(s) for s in g["seeds"])
        rows.append(
            [str(g["levels"][n]) for n in names]
            + [
                str(g["runs"]),
                _spread(g["last_switched_on_s"]),
                _count(g["rescues"]),
                _count(g["faults"]),
                seeds,
            ]
        )
    header = [[*names, "runs", "last carrier on", "lifts", "faults", "seeds"]]
    return Table("Table P.1: the groups of runs", header, rows, numeric_from=len(names))
