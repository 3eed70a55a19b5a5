"""Real robots in the simulator's place: SPICE's controllers drive them over the bridge.

`RobotPlant` is the simulator without the simulation: it folds the same events
(plans, steps, goals, calls, faults, and the robots' poses, which
`spice.robots.inputs` logs) and, each control period, sends every robot the
command its controller gives from the pose the robot reported (STAP's tracking
controller towards the current step's cell, FPSP's path follower along its plan),
within the PolyBot's speed and acceleration limits. It emits no event: where the
robots went comes back as their next poses, the run's inputs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from spice.fleets.drive import Nearby, motions
from spice.fleets.obstacles import World
from spice.fleets.simulator import Simulator
from spice.kernel.component import Emitted
from spice.kernel.strategies import PlanKind
from spice.profiles import Profile
from spice.robots.bridge import RobotBridge
from spice.sim.kinematics import POLYBOT, Limits

__all__ = ["RobotPlant", "limited"]


class RobotPlant(Simulator):
    """Drive `carriers` through `bridge` (see the module); component name `drive`."""

    name = "drive"

    def __init__(
        self,
        bridge: RobotBridge,
        world: World,
        carriers: Sequence[str],
        *,
        seed: int,
        period_ns: int,
        plan_kinds: Mapping[str, PlanKind],
        limits: Limits = POLYBOT,
        profile: Profile | None = None,
    ) -> None:
        super().__init__(world, carriers, seed=seed, period_ns=period_ns, plan_kinds=plan_kinds,
                         limits=limits, profile=profile)  # fmt: skip
        self.bridge = bridge
        self.sent: dict[str, tuple[float, float]] = {}
        """The command last sent to each robot (v, omega)."""

    def tick(self, t_ns: int) -> Emitted:
        """Send every robot on the floor its command for this period."""
        self.bridge.beat()
        if not self.bodies:
            return ()
        seen = (
            Nearby(motions(self.bodies), self.drives.follow)
            if any(self.following.values())
            else None
        )
        for cid in sorted(self.bodies):
            v = omega = 0.0
            target = None if cid in self.offline else self._target(cid)
            if target is not None:
                body = self.bodies[cid]
                path = self.paths[cid][1] if self.following.get(cid) else None
                v, omega = self.drives.command(
                    cid, body.x, body.y, body.theta, target, path, self.progress.get(cid, 0),
                    self.goal_theta.get(cid), seen, self.inside.get(cid),
                )  # fmt: skip
            v, omega = limited(self.sent.get(cid, (0.0, 0.0)), v, omega, self.dt, self.limits)
            self.sent[cid] = (v, omega)
            self.bridge.command(cid, v, omega)
        return ()


def limited(
    last: tuple[float, float], v: float, omega: float, dt: float, limits: Limits
) -> tuple[float, float]:
    """(v, omega) within the PolyBot's speeds, and within its accelerations of `last`
    (the command sent a period `dt` before)."""
    v = min(max(v, -limits.v_max), limits.v_max)
    omega = min(max(omega, -limits.omega_max), limits.omega_max)
    dv, dw = limits.a_max * dt, limits.alpha_max * dt
    v = min(max(v, last[0] - dv), last[0] + dv)
    omega = min(max(omega, last[1] - dw), last[1] + dw)
    return v, omega
