"""The seed of a real run's fork: the recorded state at T in the simulator's vocabulary.

See `spice.runtime.real_fork`, which starts a simulated system from it. The
seed holds the events that, folded into a fresh system, give every component
the recorded state; the events the carriers emit at the fork's period (their
goals and requests, and the moves of poses that did not fit the strategy); and
notes of what was chosen where the recording says nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from spice.events import (
    CarrierArrived,
    CarrierCalled,
    CarrierJoined,
    CarrierReady,
    Event,
    FaultInjected,
    GoalSet,
    ProcessingDone,
    ProcessingStarted,
    QueueAssigned,
    Registered,
    RegistrationRequested,
    StateChanged,
    TaskAssigned,
    WorkstationAssigned,
    WorkstationRequested,
)
from spice.events.kinds import GoalPurpose
from spice.production.products import Product, variant
from spice.runtime.assemble import System, obstacles_of
from spice.runtime.real_poses import PoseFitter, Where
from spice.runtime.recorded_world import RecordedWorld

__all__ = ["MOVED", "Seed", "seed_of"]

#: The `FaultInjected.kind` of a pose moved to fit the strategy.
MOVED = "moved_to_fit"
_INSIDE: dict[str, Where] = {
    "ENTER_WORKSTATION": "enter",
    "PROCESSING": "processing",
    "PROCESS_DONE": "exit",
    "EXIT_WORKSTATION": "exit",
}


@dataclass
class Seed:
    """The events that give a fresh system the recorded state, and what happens at the fork."""

    at_ns: int = 0
    """The fork's period: the first at or after the fork time."""
    fold: list[Event] = field(default_factory=list)
    live: list[Event] = field(default_factory=list)
    notes: dict[str, Any] = field(default_factory=dict)
    next_task: int = 0


def seed_of(
    world: RecordedWorld,
    system: System,
    at_ns: int,
    history: Sequence[Event],
    context: str = "",
) -> Seed:
    """The seed of `system` for the recorded `world` at `at_ns` (see the module docstring)."""
    return _Seeder(world, system, at_ns, history, context).seed()


class _Seeder:
    def __init__(
        self,
        world: RecordedWorld,
        system: System,
        at_ns: int,
        history: Sequence[Event],
        context: str,
    ) -> None:
        self.world = world
        self.system = system
        self.t = at_ns
        self.context = context
        site = system.site
        self.site = site
        self.stations = {ws.id: ws for ws in site.scenario.workstations}
        self.points = {ws: site.geometry[ws].queue_points for ws in self.stations}
        self.fitter = PoseFitter(site, obstacles_of(system.config, site), system.strategy.stepped)
        self.fourth_ends_early = system.config.run_profile().defects.fourth_variant_three_steps
        self.max_task = max((e.task_id for e in history if isinstance(e, TaskAssigned)), default=-1)
        self.out = Seed(at_ns=at_ns, next_task=self.max_task + 1)
        self.roles: dict[str, tuple[str, str | None, str]] = {}
        self.late: list[Event] = []
        """The seed's workstation visits, folded after every carrier's product: a step
        done earlier must not end a processing under way."""

    def seed(self) -> Seed:
        out = self.out
        out.notes = {"at_s": self.t / 1e9, "carriers": {}, "workstations": {}}
        for ws in sorted(self.stations):
            self._station(ws)
        roles = self.roles = self._roles()
        products: dict[str, tuple[Product | None, str]] = {}
        for cid, (role, station, _) in sorted(roles.items()):
            product, why = products[cid] = self._product(cid, role, station)
            if product is None and role not in ("STARTUP", "READY_FOR_TASK"):
                roles[cid] = ("READY_FOR_TASK", None, why)
                products[cid] = (None, "")
        # Inside a workstation first: those places are fixed; then the queues, then the rest.
        order = sorted(roles, key=lambda c: (_RANK[roles[c][0]], c))
        for cid in order:
            self._carrier(cid, *roles[cid], *products[cid])
        out.fold += self.late
        return out

    # -- workstations --------------------------------------------------------

    def _station(self, ws: str) -> None:
        t, kind = self.t, self.stations[ws].type
        recorded = self.world.stations.get(ws)
        self.out.fold += [
            RegistrationRequested(t_ns=t, source=ws, agent=ws, kind=kind),
            Registered(t_ns=t, source="swarm_manager", agent=ws, kind=kind),
            StateChanged(t_ns=t, source=ws, old="STARTUP", new="READY_FOR_ROBOT"),
        ]
        self.out.notes["workstations"][ws] = {
            "recorded": None if recorded is None else recorded.state,
            "registered": "recorded" if recorded is not None else "at the fork",
        }

    # -- carriers: what each one is at the fork ------------------------------

    def _roles(self) -> dict[str, tuple[str, str | None, str]]:
        """Carrier -> (its state in the seed, workstation, why it differs from the recording)."""
        world = self.world
        roles: dict[str, tuple[str, str | None, str]] = {}
        inside: dict[str, str] = {}
        for cid in sorted(world.carriers):
            c = world.carriers[cid]
            if c.pose is None:
                continue  # never seen: not on the floor at T
            state = c.state
            target = world.target(cid)
            if state == "STARTUP":
                roles[cid] = ("STARTUP" if not c.registered else "READY_FOR_TASK", None, "")
            elif c.task_id is None or state in ("READY_FOR_TASK", "ERROR"):
                roles[cid] = ("READY_FOR_TASK", None, "" if state == "READY_FOR_TASK" else
                              f"recorded {state} without a task")  # fmt: skip
            elif state in _INSIDE:
                if target is None or target not in self.stations:
                    roles[cid] = ("FIND_WORKSTATION", None, "the workstation it was in is unknown")
                elif target in inside:
                    roles[cid] = ("FIND_WORKSTATION", None, f"{inside[target]} is in {target}")
                else:
                    inside[target] = cid
                    state = "EXIT_WORKSTATION" if state == "PROCESS_DONE" else state
                    roles[cid] = (state, target, "")
            elif state in ("REGISTER_WORK", "ENQUEUED"):
                if target is None or target not in self.stations:
                    roles[cid] = ("FIND_WORKSTATION", None, "the workstation it queued for is "
                                  "unknown (never called in)")  # fmt: skip
                else:
                    roles[cid] = ("ENQUEUED", target, "")
            else:
                roles[cid] = ("FIND_WORKSTATION", None, "" if state == "FIND_WORKSTATION" else
                              f"recorded {state}")  # fmt: skip
        # The queues in the new layout: the carrier inside holds a point too.
        for ws in sorted(self.stations):
            room = len(self.points[ws]) - (1 if ws in inside else 0)
            for k, cid in enumerate(c for c in world.queue_of(ws) if roles.get(c, ("",))[0]
                                    == "ENQUEUED"):  # fmt: skip
                if k >= room:
                    roles[cid] = ("FIND_WORKSTATION", None, f"the queue of {ws} is full")
        return roles

    def _carrier(
        self, cid: str, role: str, ws: str | None, why: str, product: Product | None, choice: str
    ) -> None:
        """Seed one carrier in its `role`, with its `product` (its variant chosen as `choice`)."""
        c = self.world.carriers[cid]
        assert c.pose is not None
        where = _INSIDE.get(role, "floor") if ws is not None else "floor"
        fitted = self.fitter.fit(cid, c.pose, where, ws, f"{self.context}at the fork: ")
        x, y, theta = fitted.x, fitted.y, fitted.theta
        t, out = self.t, self.out
        fold = out.fold
        fold.append(CarrierJoined(t_ns=t, source="operator", carrier=cid, x=x, y=y, theta=theta))
        if fitted.moved:
            out.live.append(
                FaultInjected(t_ns=t, source="fork", target=cid, kind=MOVED, detail=fitted.moved)
            )
        note: dict[str, Any] = {"recorded": c.state, "as": role, "moved": fitted.moved or None}
        if why:
            note["why"] = why
        out.notes["carriers"][cid] = note
        if role == "STARTUP":
            out.live.append(RegistrationRequested(t_ns=t, source=cid, agent=cid, kind="carrier"))
            return
        fold += [
            Registered(t_ns=t, source="swarm_manager", agent=cid, kind="carrier"),
            StateChanged(t_ns=t, source=cid, old="STARTUP", new="READY_FOR_TASK"),
        ]
        if role == "READY_FOR_TASK":
            out.live.append(self._goal(cid, x, y, 0.0, "park"))
            return
        assert product is not None and c.task_id is not None
        note.update(task=c.task_id, variant=product.variant, variant_from=choice)
        done = list(product.done)
        exiting = role == "EXIT_WORKSTATION"
        if exiting:
            done = done[:-1]  # the step of the workstation it is leaving, done below
        fold += [
            TaskAssigned(t_ns=t, source="task_allocator", carrier=cid, task_id=c.task_id,
                         variant=product.variant, stages=product.stages),
            StateChanged(t_ns=t, source=cid, old="READY_FOR_TASK", new="FIND_WORKSTATION"),
        ]  # fmt: skip
        for step in done:
            station = self._of_type(step)
            fold.append(ProcessingDone(t_ns=t, source=station, carrier=cid, workstation=station,
                                       step=step))  # fmt: skip
        note["done"] = list(product.done)
        if ws is None:
            options = Product(product.variant, product.stages, tuple(done)).options()
            out.live.append(WorkstationRequested(t_ns=t, source=cid, carrier=cid,
                            task_id=c.task_id, types=options, x=x, y=y))  # fmt: skip
            return
        self._at_station(cid, role, ws, x, y, note)

    def _at_station(
        self, cid: str, role: str, ws: str, x: float, y: float, note: dict[str, Any]
    ) -> None:
        t, out, fold = self.t, self.out, self.late
        step = self.stations[ws].type
        slot = self._slots(ws).index(cid)
        point = self.points[ws][slot]
        note.update(workstation=ws, slot=slot)
        fold += [
            WorkstationAssigned(t_ns=t, source="workstation_allocator", carrier=cid,
                                workstation=ws, step=step,
                                strategy=self.system.config.allocator, score=0.0),
            StateChanged(t_ns=t, source=cid, old="FIND_WORKSTATION", new="REGISTER_WORK"),
            QueueAssigned(t_ns=t, source=ws, carrier=cid, workstation=ws, slot=slot, x=point.x,
                          y=point.y, theta=point.theta),
            StateChanged(t_ns=t, source=cid, old="REGISTER_WORK", new="ENQUEUED"),
        ]  # fmt: skip
        if role == "ENQUEUED":
            out.live.append(self._goal(cid, point.x, point.y, point.theta, "queue"))
            return
        geometry = self.site.geometry[ws]
        fold += [
            CarrierReady(t_ns=t, source=cid, carrier=cid, workstation=ws),
            CarrierCalled(t_ns=t, source=ws, carrier=cid, workstation=ws),
            StateChanged(t_ns=t, source=ws, old="READY_FOR_ROBOT", new="ROBOT_ENTERING"),
            StateChanged(t_ns=t, source=cid, old="ENQUEUED", new="ENTER_WORKSTATION"),
        ]
        if role == "ENTER_WORKSTATION":
            p = geometry.processing
            out.live.append(self._goal(cid, p.x, p.y, p.theta, "processing"))
            return
        recorded = self.world.stations.get(ws)
        since = recorded.processing_since_ns if recorded is not None else None
        started = t if since is None or since > t else since
        fold += [
            CarrierArrived(t_ns=t, source=cid, carrier=cid, workstation=ws, at="processing"),
            StateChanged(t_ns=t, source=ws, old="ROBOT_ENTERING", new="PROCESSING"),
            StateChanged(t_ns=t, source=cid, old="ENTER_WORKSTATION", new="PROCESSING"),
            ProcessingStarted(t_ns=started, source=ws, carrier=cid, workstation=ws, step=step),
        ]
        if role == "PROCESSING":
            note["processing_since_s"] = started / 1e9
            return
        fold += [
            ProcessingDone(t_ns=t, source=ws, carrier=cid, workstation=ws, step=step),
            StateChanged(t_ns=t, source=ws, old="PROCESSING", new="ROBOT_EXITING"),
            StateChanged(t_ns=t, source=cid, old="PROCESSING", new="EXIT_WORKSTATION"),
        ]
        e = geometry.exit
        out.live.append(self._goal(cid, e.x, e.y, e.theta, "exit"))

    def _slots(self, ws: str) -> list[str]:
        """The carriers holding `ws`'s queue points in the seed: the queue in its recorded
        order, then the carrier inside."""
        roles = self.roles
        queued = [c for c in self.world.queue_of(ws) if roles.get(c, ("", None))[:2] ==
                  ("ENQUEUED", ws)]  # fmt: skip
        inside = [c for c in sorted(roles) if roles[c][1] == ws and roles[c][0] != "ENQUEUED"]
        return [*queued, *inside]

    # -- products ------------------------------------------------------------

    def _product(self, cid: str, role: str, ws: str | None) -> tuple[Product | None, str]:
        """The carrier's product with its steps done, and how its variant was chosen."""
        c = self.world.carriers[cid]
        if c.task_id is None or role in ("STARTUP", "READY_FOR_TASK"):
            return None, ""
        needs = self.stations[ws].type if ws is not None else None
        exiting = role == "EXIT_WORKSTATION"
        done = list(c.done)
        if exiting and needs is not None and (not done or done[-1] != needs):
            done.append(needs)  # its processing ended, though the recording did not say so
        if c.variant:
            candidates = [(c.variant, "recorded")]
        else:
            candidates = [
                (variant(c.task_id + j, fourth_ends_early=self.fourth_ends_early)[0],
                 "the allocator's cycle from the task id, fitting the steps done")
                for j in range(4)
            ]  # fmt: skip
        for name, how in candidates:
            stages = _stages(name, self.fourth_ends_early)
            if stages is None:
                continue
            product = _with_done(Product(name, stages), done[:-1] if exiting else done)
            if product is None:
                continue
            if needs is not None and needs not in product.options():
                continue
            if exiting:
                product = product.with_done(needs)  # type: ignore[arg-type]
            return product, how
        return None, (
            f"no product variant has the steps {done} done"
            + ("" if needs is None else f" and {needs} next")
            + "; its task is dropped"
        )

    def _of_type(self, step: str) -> str:
        return next(ws for ws in sorted(self.stations) if self.stations[ws].type == step)

    def _goal(self, cid: str, x: float, y: float, theta: float, purpose: GoalPurpose) -> GoalSet:
        theta = 0.0 if math.isnan(theta) else theta
        return GoalSet(t_ns=self.t, source=cid, carrier=cid, x=x, y=y, theta=theta,
                       purpose=purpose)  # fmt: skip


_RANK = {"PROCESSING": 0, "PROCESS_DONE": 1, "EXIT_WORKSTATION": 1, "ENTER_WORKSTATION": 1,
         "ENQUEUED": 2, "FIND_WORKSTATION": 3, "READY_FOR_TASK": 3, "STARTUP": 3}  # fmt: skip


def _stages(name: str, fourth_ends_early: bool) -> tuple[tuple[str, ...], ...] | None:
    for k in range(4):
        found, stages = variant(k, fourth_ends_early=fourth_ends_early)
        if found == name:
            return stages
    return None


def _with_done(product: Product, steps: Sequence[str]) -> Product | None:
    for step in steps:
        if step not in product.options():
            return None
        product = product.with_done(step)
    return product
