"""The type store of one bag: the bag's own message definitions first, then SPICE's.

An MCAP bag (and a rosbag2 sqlite3 file of schema 4 or later) carries the
definition of every type it holds; a Humble `.db3` bag carries none. The store
for a bag is a fresh copy of rosbags' Humble store (never the shared one of
`spice.ros2.types`) with the bag's definitions registered first and the
`spice_msgs` definitions of `spice.ros2.types` only for the types the bag does
not define, so a bag that says what its messages are is read by what it says.
A bag definition that contradicts a Humble type of the same name cannot
replace it; the store keeps Humble's and the conflict is reported.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype  # type: ignore[attr-defined]

from spice.ros2.types import spice_types

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = ["BagTypes", "bag_types"]

_IDL_SEPARATOR = "=" * 80 + "\n"


@dataclass
class BagTypes:
    """A bag's type store and what building it found."""

    store: Typestore
    from_bag: set[str] = field(default_factory=set)
    """Types registered from the bag's own definitions."""
    notes: list[str] = field(default_factory=list)
    """One line per definition that could not be used, and why."""

    def knows(self, msgtype: str) -> bool:
        """Whether messages of `msgtype` can be deserialized: it and every type it uses are
        defined (checked on the definitions, without compiling a deserializer)."""
        seen: set[str] = set()
        todo = [msgtype]
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            definition = self.store.fielddefs.get(name)
            if definition is None:
                return False
            todo += [ref for _, node in definition[1] if (ref := _referenced(node)) is not None]
        return True


def _referenced(node: Any) -> str | None:
    """The message type a field uses (directly or as its array's items), if any."""
    while node[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        node = node[1][0]
    return node[1] if node[0] == Nodetype.NAME else None


def bag_types(definitions: Iterable[tuple[str, str, str]]) -> BagTypes:
    """The store for a bag whose topics carry `(msgtype, format, text)` definitions.

    `format` is `msg`, `idl` or empty (no definition: the topic's type must be
    a Humble or `spice_msgs` type).
    """
    result = BagTypes(get_typestore(Stores.ROS2_HUMBLE))
    for msgtype, fmt, text in sorted(set(definitions)):
        if not fmt or not text:
            continue
        try:
            parsed = _parse(msgtype, fmt, text)
        except Exception as err:  # the parser raises its own exception types
            result.notes.append(f"the bag's definition of {msgtype} does not parse ({err})")
            continue
        for name, typ in sorted(parsed.items()):
            _register(result, name, typ, from_bag=True)
    for name, typ in spice_types().items():
        if name not in result.store.fielddefs:
            _register(result, name, typ, from_bag=False)
    return result


def _parse(msgtype: str, fmt: str, text: str) -> dict[str, Any]:
    if fmt == "msg":
        return dict(get_types_from_msg(text, msgtype))
    types: dict[str, Any] = {}
    parts = text.split(_IDL_SEPARATOR)[1:] if text.startswith(_IDL_SEPARATOR) else [text]
    for part in parts:
        idl = part.split("\n", 1)[1] if part.startswith("IDL: ") else part
        types.update(get_types_from_idl(idl))
    return types


def _register(result: BagTypes, name: str, typ: Any, *, from_bag: bool) -> None:
    store = result.store
    have = store.fielddefs.get(name)
    try:
        store.register({name: typ})
    except Exception:  # TypesysError: present with a different definition
        result.notes.append(
            f"the bag's definition of {name} differs from ROS 2 Humble's; Humble's is used"
        )
        return
    if from_bag and have is None:
        result.from_bag.add(name)
