"""Every event type is a frozen, slotted, keyword-only record with a derived schema."""

from __future__ import annotations

import inspect
import typing

import msgspec
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.events import CATALOG, Event, Pose, json_schema, schema_bytes
from tests.strategies import events_of

TYPES = list(CATALOG.values())
IDS = [cls.__name__ for cls in TYPES]


def test_catalog_covers_every_area() -> None:
    areas = {topic.split("/")[1] for topic in CATALOG}
    assert areas == {"run", "fleet", "production", "traffic", "sim", "faults", "ros"}


@pytest.mark.parametrize("cls", TYPES, ids=IDS)
@settings(max_examples=10)
@given(data=st.data())
def test_events_are_frozen_and_slotted(cls: type[Event], data: st.DataObject) -> None:
    event = data.draw(events_of(cls))
    with pytest.raises(AttributeError):
        event.t_ns = 1  # type: ignore[misc]
    assert not hasattr(event, "__dict__")
    hash(event)  # frozen structs with tuple fields are hashable


@pytest.mark.parametrize("cls", TYPES, ids=IDS)
def test_fields_are_keyword_only_and_immutable_types(cls: type[Event]) -> None:
    params = inspect.signature(cls).parameters.values()
    assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params)
    names = [f.name for f in msgspec.structs.fields(cls)]
    assert names[:2] == ["t_ns", "source"]
    for field in msgspec.structs.fields(cls):
        origin = typing.get_origin(field.type) or field.type
        assert origin not in (list, dict, set), f"{cls.__name__}.{field.name} is mutable"


@pytest.mark.parametrize("cls", TYPES, ids=IDS)
def test_schema_is_derived_from_the_type(cls: type[Event]) -> None:
    schema = json_schema(cls)
    fields = {f.name for f in msgspec.structs.fields(cls)}
    assert schema["title"] == cls.schema_name
    assert schema["type"] == "object"
    assert set(schema["properties"]) == fields
    required = {f.name for f in msgspec.structs.fields(cls) if f.required}
    assert set(schema.get("required", ())) == required
    assert msgspec.json.decode(schema_bytes(cls)) == msgspec.json.decode(
        msgspec.json.encode(schema)
    )


def test_topics_name_their_area_and_are_unique() -> None:
    assert len(set(CATALOG)) == len(CATALOG)
    for topic, cls in CATALOG.items():
        assert cls.topic == topic
        assert cls.schema_name.split(".")[1] == topic.split("/")[1]


def test_a_second_type_for_a_topic_is_refused() -> None:
    with pytest.raises(TypeError, match="taken"):

        class Duplicate(Event, frozen=True, kw_only=True):
            topic: typing.ClassVar[str] = Pose.topic


def test_a_malformed_topic_is_refused() -> None:
    with pytest.raises(TypeError, match="/area/name"):

        class Bad(Event, frozen=True, kw_only=True):
            topic: typing.ClassVar[str] = "no-slash"


@given(events_of(Pose))
def test_json_encoding_roundtrips(event: Pose) -> None:
    assert msgspec.json.decode(msgspec.json.encode(event), type=Pose) == event
