"""A DDS domain to meet ROS 2 robots in, and the QoS ROS 2 gives their topics.

CycloneDDS is ROS 2 Humble's default middleware; a participant here is one more
node on the robots' network. `open_domain` pins the domain to one network
interface when asked (`lo` in tests and for virtual robots on this machine),
otherwise CycloneDDS picks as it does for ROS 2 (its `CYCLONEDDS_URI` included).
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import Domain, DomainParticipant

from spice.errors import UsageError

__all__ = ["COMMANDS", "POSES_IN", "TF_OUT", "open_domain"]

#: Velocity commands: reliable, keep last 10, volatile (rclcpp's default publisher QoS,
#: which the PolyBots' base driver subscribes with).
COMMANDS = Qos(
    Policy.Reliability.Reliable(max_blocking_time=0),
    Policy.History.KeepLast(10),
    Policy.Durability.Volatile,
)
#: Poses read: the sensor-data profile (best effort, keep last 5), which matches a
#: reliable `/tf` publisher as well as a best-effort one and never stalls on a lost sample.
POSES_IN = Qos(
    Policy.Reliability.BestEffort,
    Policy.History.KeepLast(5),
    Policy.Durability.Volatile,
)
#: Poses published by a virtual robot: what tf2_ros's TransformBroadcaster offers
#: (reliable, keep last 100, volatile).
TF_OUT = Qos(
    Policy.Reliability.Reliable(max_blocking_time=0),
    Policy.History.KeepLast(100),
    Policy.Durability.Volatile,
)

_MAX_DOMAIN = 232  # DDS's port mapping leaves ids 0 to 232


def open_domain(
    domain_id: int, interface: str | None = None
) -> tuple[Domain | None, DomainParticipant]:
    """A participant on `domain_id`, on `interface` only when one is named (`lo`: this
    machine alone); the domain object is kept alive with it."""
    if not 0 <= domain_id <= _MAX_DOMAIN:
        raise UsageError(f"--domain {domain_id}: expected a DDS domain id from 0 to {_MAX_DOMAIN}")
    domain = None
    if interface is not None:
        # A process configures a domain once; its later participants share it.
        held = _DOMAINS.get(domain_id)
        if held is None:
            config = (
                "<CycloneDDS><Domain><General><Interfaces>"
                f"<NetworkInterface name={quoteattr(interface)}/>"
                "</Interfaces></General></Domain></CycloneDDS>"
            )
            held = _DOMAINS[domain_id] = (Domain(domain_id, config), interface)
        elif held[1] != interface:
            raise UsageError(
                f"--interface {interface}: DDS domain {domain_id} is on {held[1]} in this "
                "process already; expected the same interface"
            )
        domain = held[0]
    return domain, DomainParticipant(domain_id)


_DOMAINS: dict[int, tuple[Domain, str]] = {}
