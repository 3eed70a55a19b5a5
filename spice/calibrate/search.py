"""`calibrate`: fit a profile's values with differential evolution, candidates as campaigns.

Each candidate is the starting profile with the parameters set to one point:
its profile file and campaign go to `DIR/candidates/ID.toml` and `DIR/candidates/ID/`
(ID: a digest of the values), every campaign with the same seeds (common
random numbers: candidates differ by their values, not by their luck). The
optimiser is scipy's differential evolution (global, derivative-free, happy
with a noisy objective of a handful of bounded parameters), seeded, so a rerun
proposes the same candidates in the same order; each evaluation is appended to
`DIR/history.jsonl` as it ends, and a rerun takes the ones found there instead
of simulating them again: a killed calibration resumes where it stopped.

The start is evaluated first: its loss is the "before" of `calibration.json`.
The best candidate becomes `DIR/fitted.toml`, a profile file any run, campaign
or calibration can name; `DIR/loss.png` plots the loss of every evaluation.
Then the start and the best run again on the validation campaign's seeds
(`DIR/validation/ID/`): the best of many noisy draws is partly the luckiest,
and only fresh seeds say whether the fit holds (`calibration.json`'s
`validation.holds`, and the command's last line).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import differential_evolution

from spice.calibrate.loss import Groups, Loss, groups_of, loss_against_reference, loss_against_runs
from spice.calibrate.spec import Calibration
from spice.campaign.plan import Plan, plan_runs
from spice.campaign.runner import run_campaign
from spice.errors import SpiceError, UsageError
from spice.progress import progress as progress_bar

if TYPE_CHECKING:
    from spice.report.reference import Reference

__all__ = ["CalibrationResult", "Evaluation", "calibrate", "candidate_id", "report_of"]

HISTORY = "history.jsonl"
_DIGITS = 4


@dataclass(frozen=True)
class Evaluation:
    """One candidate and its loss."""

    index: int
    id: str
    values: dict[str, float]
    loss: float
    errors: float | None
    metrics: float | None
    terms: dict[str, float]
    broken_runs: int = 0
    wall_s: float = 0.0

    def record(self) -> dict[str, Any]:
        """The JSON line of `history.jsonl`."""
        return dataclasses.asdict(self)


@dataclass
class CalibrationResult:
    """What a calibration did and found."""

    out_dir: Path
    start: Evaluation
    best: Evaluation
    evaluations: list[Evaluation]
    """Every evaluation of this calibration, in the optimiser's order (resumed ones too)."""
    simulated: int
    """How many of them this call simulated (the others came from the history)."""
    files: list[Path]
    validation: dict[str, Evaluation] = dataclasses.field(default_factory=dict)
    """The start and the best evaluated again on the validation campaign, by id."""

    @property
    def holds(self) -> bool:
        """Whether the best beats the start on the validation campaign's seeds too."""
        return self.validation[self.best.id].loss < self.validation[self.start.id].loss


def candidate_id(values: dict[str, float]) -> str:
    """The candidate's name: 12 hex digits of SHA-256 of its values as canonical JSON."""
    text = json.dumps(values, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def calibrate(
    cal: Calibration,
    out_dir: str | os.PathLike[str],
    *,
    jobs: int | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    progress: bool = True,
) -> CalibrationResult:
    """Fit `cal`'s parameters; every candidate a campaign in `out_dir/candidates`."""
    out = Path(out_dir).absolute()
    out.mkdir(parents=True, exist_ok=True)
    _claim(out, cal)
    target = _target(cal)
    known = _history(out / HISTORY)
    evaluations: list[Evaluation] = []
    simulated = 0
    bar = progress_bar(
        total=cal.evaluations + 1,
        desc=cal.name,
        unit="candidate",
        file=sys.stderr,
        disable=not progress,
        dynamic_ncols=True,
    )

    def evaluate(x: Any) -> float:
        nonlocal simulated
        values = {p.key: float(f"{v:.{_DIGITS}g}") for p, v in zip(cal.parameters, x, strict=True)}
        cid = candidate_id(values)
        if cid in known:
            found = dataclasses.replace(known[cid], index=len(evaluations))
        else:
            found = _evaluate(
                cal, out, cid, values, target, len(evaluations), jobs, executor, scheduler
            )
            known[cid] = found
            simulated += 1
            with open(out / HISTORY, "a", encoding="utf-8") as f:
                f.write(json.dumps(found.record(), sort_keys=True) + "\n")
                f.flush()
                os.fsync(f.fileno())
        evaluations.append(found)
        best = min(e.loss for e in evaluations)
        bar.set_postfix_str(f"loss {found.loss:.3f}, best {best:.3f}", refresh=False)
        bar.update()
        return found.loss

    with bar:
        evaluate(np.array(cal.start))
        differential_evolution(
            evaluate,
            [(p.low, p.high) for p in cal.parameters],
            x0=np.array(cal.start),
            seed=cal.seed,
            popsize=cal.popsize,
            maxiter=cal.maxiter,
            tol=0.0,  # run every generation asked for: the budget, not a noisy plateau, ends it
            polish=False,  # a gradient polish of a noisy objective chases the noise
            init="latinhypercube",
            updating="deferred",
        )
    start = evaluations[0]
    best = min(evaluations, key=lambda e: (e.loss, e.index))
    validation = {
        e.id: _evaluate(
            cal, out, e.id, e.values, target, -1, jobs, executor, scheduler, validating=True
        )
        for e in {start.id: start, best.id: best}.values()  # once if the start is the best
    }
    files = _write_outputs(cal, out, start, best, evaluations, validation)
    return CalibrationResult(out, start, best, evaluations, simulated, files, validation)


def _claim(out: Path, cal: Calibration) -> None:
    """Refuse a folder that holds another calibration's history (its candidates differ)."""
    spec = {
        "profile": cal.profile.canonical(),
        "campaign": dataclasses.asdict(cal.campaign),
        "parameters": [dataclasses.asdict(p) for p in cal.parameters],
        "target": [cal.reference, str(cal.runs), list(cal.metrics), list(cal.errors)],
        "weights": cal.weights,
    }
    text = json.dumps(spec, sort_keys=True, separators=(",", ":"))
    path = out / "calibration-spec.json"
    if path.exists() and path.read_text(encoding="utf-8") != text:
        raise UsageError(
            f"{out}: holds a calibration of another file or version of it "
            f"({path.name} differs); give another -o folder, or empty this one"
        )
    path.write_text(text, encoding="utf-8")


Target = Callable[[Groups], Loss]


def _target(cal: Calibration) -> Target:
    if cal.reference is not None:
        from spice.report.reference import load_reference

        ref = load_reference(cal.reference)
        return lambda g: loss_against_reference(g, ref, cal.metrics, cal.errors, cal.weights)
    assert cal.runs is not None
    real = groups_of(report_of(cal.runs))
    if not real.values:
        raise SpiceError(f"{cal.runs}: no runs with metrics to calibrate to")
    return lambda g: loss_against_runs(g, real, cal.metrics, cal.errors, cal.weights)


def report_of(folder: Path, reference: Reference | None = None) -> dict[str, Any]:
    """The report dict of a folder of runs (its runs.duckdb, or its logs), with the
    `reference`'s replication if one is given."""
    from spice.report.document import build_report
    from spice.report.document_data import load_dataset, open_source

    con, kind = open_source(folder)
    try:
        data = load_dataset(con, str(folder.resolve()), kind, (), 600.0)
        return build_report(data, reference=reference)
    finally:
        con.close()


def _evaluate(
    cal: Calibration,
    out: Path,
    cid: str,
    values: dict[str, float],
    target: Target,
    index: int,
    jobs: int | None,
    executor: str,
    scheduler: str | None,
    *,
    validating: bool = False,
) -> Evaluation:
    """One candidate's loss: its profile file, its campaign (or the validation's), its report."""
    started = time.perf_counter()
    folder = out / "candidates"
    folder.mkdir(exist_ok=True)
    profile = cal.profile.with_values(values, name=f"{cal.profile.name}-{cid}")
    profile_path = folder / f"{cid}.toml"
    profile_path.write_text(profile.to_toml(), encoding="utf-8")
    design = cal.validation_campaign if validating else cal.campaign
    campaign = dataclasses.replace(design, profile=str(profile_path))
    plan = Plan(campaign, plan_runs(campaign, source=cal.file))
    runs = (out / "validation" if validating else folder) / cid
    # Candidates are judged by their numbers alone: their logs go without viewer channels.
    result = run_campaign(
        plan, runs, jobs, progress=False, executor=executor, scheduler=scheduler, scene=False
    )
    loss = target(groups_of(report_of(runs)))
    return Evaluation(
        index, cid, values, loss.loss, loss.errors, loss.metrics, loss.terms,
        len(result.broken), time.perf_counter() - started,
    )  # fmt: skip


def _history(path: Path) -> dict[str, Evaluation]:
    """The evaluations a previous call recorded (a torn last line, from a kill, is ignored)."""
    known: dict[str, Evaluation] = {}
    if not path.exists():
        return known
    lines = path.read_text(encoding="utf-8").splitlines()
    for number, line in enumerate(lines, 1):
        try:
            record = json.loads(line)
            found = Evaluation(**record)
        except (json.JSONDecodeError, TypeError) as err:
            if number == len(lines):
                break  # the line a killed call was writing: that candidate runs again
            raise SpiceError(f"{path}: line {number}: not an evaluation ({err})") from None
        known[found.id] = found
    return known


def _write_outputs(
    cal: Calibration,
    out: Path,
    start: Evaluation,
    best: Evaluation,
    evaluations: list[Evaluation],
    validation: dict[str, Evaluation],
) -> list[Path]:
    fitted = cal.profile.with_values(best.values, name=f"{cal.profile.name}-fitted")
    before, after = validation[start.id].loss, validation[best.id].loss
    verdict = "holds" if after < before else "does NOT hold: keep the start's values"
    header = (
        f"# Fitted by `spice calibrate {cal.file}`: loss {start.loss:.4g} at the start "
        f"({cal.profile.name}), {best.loss:.4g} fitted, after {len(evaluations)} evaluations.\n"
        f"# On the validation seeds (base seed {cal.validation_campaign.base_seed}): "
        f"{before:.4g} at the start, {after:.4g} fitted: the fit {verdict}.\n"
    )
    paths = [out / "fitted.toml", out / "calibration.json", out / "loss.png"]
    paths[0].write_text(header + fitted.to_toml(), encoding="utf-8")
    summary = {
        "name": cal.name,
        "file": cal.file,
        "profile": cal.profile.name,
        "target": {
            "reference": cal.reference,
            "runs": None if cal.runs is None else str(cal.runs),
            "metrics": list(cal.metrics),
            "errors": list(cal.errors),
            "weights": cal.weights,
        },
        "campaign": {"runs": len(cal.plan.runs), "duration_s": cal.campaign.duration_s},
        "parameters": [dataclasses.asdict(p) for p in cal.parameters],
        "optimiser": {
            "method": "scipy.optimize.differential_evolution",
            "seed": cal.seed,
            "popsize": cal.popsize,
            "maxiter": cal.maxiter,
        },
        "evaluations": len(evaluations),
        "start": start.record(),
        "best": best.record(),
        "validation": {
            "base_seed": cal.validation_campaign.base_seed,
            "repetitions": cal.validation_campaign.repetitions,
            "runs": len(plan_runs(cal.validation_campaign)),
            "start": validation[start.id].record(),
            "best": validation[best.id].record(),
            "holds": after < before,
        },
        "history": HISTORY,
    }
    paths[1].write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    _plot(paths[2], cal, evaluations)
    return paths


def _plot(path: Path, cal: Calibration, evaluations: list[Evaluation]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = [e.index for e in evaluations]
    y = [e.loss for e in evaluations]
    best = np.minimum.accumulate(y)
    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=120)
    ax.scatter(x, y, s=14, color="#888888", label="candidate")
    ax.step(x, best, where="post", color="#c0392b", label="best so far")
    ax.axhline(y[0], color="#2c7fb8", linestyle="--", linewidth=1, label=f"start ({y[0]:.3g})")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("loss")
    ax.set_title(f"{cal.name}: {len(cal.parameters)} parameters, best {best[-1]:.3g}")
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
