"""Scenario files: the shipped lab, and every kind of mistake named by its field."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from typing import Any

import pytest

from spice.errors import ConfigError
from spice.floor import Pose2D
from spice.scenario import Carriers, load_scenario, shipped_scenarios

ROOT = Path(__file__).resolve().parents[1]
LAB = ROOT / "spice" / "data" / "scenarios" / "lab.toml"
MAP = ROOT / "fixtures" / "maps" / "a4_lab.yaml"


def test_lab_by_name() -> None:
    scenario = load_scenario("lab")
    assert scenario.name == "lab"
    assert "lab" in shipped_scenarios()
    assert scenario.floor == (ROOT / "spice" / "data" / "maps" / "a4_lab.yaml").resolve()
    assert [s.id for s in scenario.workstations] == [
        "back_cover_cell",
        "drill_cell",
        "fuses_cell",
        "lid_cell",
    ]
    fuses = scenario.workstation("fuses_cell")
    assert (fuses.type, fuses.x, fuses.y, fuses.heading) == ("fuses", 7.0, 4.0, 0.0)
    assert {s.processing_s for s in scenario.workstations} == {5.0}
    assert scenario.carriers.ids == tuple(f"polybot0{n}" for n in range(1, 6))
    assert scenario.start == Pose2D(4.25, 1.25, math.pi / 2)
    assert dict(scenario.params) == {}
    assert scenario.floor_map().shape == (129, 191)


def test_lab_by_path_equals_by_name() -> None:
    assert load_scenario(LAB) == load_scenario("lab")
    assert load_scenario(str(LAB)) == load_scenario("lab")


def test_shipped_map_is_the_fixture_map() -> None:
    for name in ("a4_lab.yaml", "a4_lab.pgm"):
        shipped = ROOT / "spice" / "data" / "maps" / name
        assert shipped.read_bytes() == (ROOT / "fixtures" / "maps" / name).read_bytes()


def test_fpsp_variant_loads() -> None:
    scenario = load_scenario(ROOT / "fixtures" / "scenarios" / "lab_fpsp.toml")
    drill = scenario.workstation("drill_cell").geometry()
    assert (drill.entry.x, drill.entry.y) == pytest.approx((5.0, 4.0))
    assert (drill.exit.x, drill.exit.y) == pytest.approx((5.0, 5.0))


def test_carrier_ids_pad_to_the_count() -> None:
    assert Carriers(3).ids == ("polybot01", "polybot02", "polybot03")
    assert Carriers(120, "bot").ids[-1] == "bot120"
    assert Carriers(120, "bot").ids[0] == "bot001"


# --- bad scenarios -------------------------------------------------------------------------


def lab_doc() -> dict[str, Any]:
    doc = tomllib.loads(LAB.read_text())
    doc["floor"] = str(MAP)
    return doc


def dump(doc: dict[str, Any]) -> str:
    """TOML for the scenario shape (scalars, tables, arrays of tables); enough for tests."""
    lines: list[str] = []
    tables = {k: v for k, v in doc.items() if isinstance(v, dict)}
    arrays = {k: v for k, v in doc.items() if isinstance(v, list) and v and isinstance(v[0], dict)}
    for key, value in doc.items():
        if key not in tables and key not in arrays:
            lines.append(f"{key} = {literal(value)}")
    for key, table in tables.items():
        lines.append(f"[{key}]")
        lines += [f"{k} = {literal(v)}" for k, v in table.items()]
    for key, items in arrays.items():
        for item in items:
            lines.append(f"[[{key}]]")
            lines += [f"{k} = {literal(v)}" for k, v in item.items()]
    return "\n".join(lines) + "\n"


def literal(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, list):
        return "[" + ", ".join(literal(v) for v in value) + "]"
    return repr(value)


def refused(tmp_path: Path, doc: dict[str, Any] | str) -> str:
    path = tmp_path / "lab.toml"
    path.write_text(doc if isinstance(doc, str) else dump(doc))
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_dump_roundtrips_the_lab(tmp_path: Path) -> None:
    (tmp_path / "lab.toml").write_text(dump(lab_doc()))
    assert load_scenario(tmp_path / "lab.toml").workstations == load_scenario("lab").workstations


def edit(changes: dict[str, Any]) -> dict[str, Any]:
    """The lab document with each field at a path (dots, [i]) set, or deleted for `...`."""
    doc = copy.deepcopy(lab_doc())
    for path, value in changes.items():
        *parents, last = path.replace("[", ".").replace("]", "").split(".")
        node: Any = doc
        for part in parents:
            node = node[int(part)] if part.isdigit() else node[part]
        key: Any = int(last) if last.isdigit() else last
        if value is ...:
            del node[key]
        else:
            node[key] = value
    return doc


W0, W1, W2, W3 = (f"workstations[{i}]" for i in range(4))  # fuses, drill, lid, back_cover
BAD: list[tuple[dict[str, Any], str, str]] = [
    # (fields changed, field named in the message, what the message says)
    ({"colour": "red"}, "colour", "is not a known key"),
    ({f"{W1}.speed": 2.0}, f"{W1}.speed", "is not a known key"),
    ({"carriers.size": 3}, "carriers.size", "is not a known key"),
    ({"start.z": 0.0}, "start.z", "is not a known key"),
    ({"processing.paint": 3.0}, "processing.paint", "is not a known key"),
    (
        {f"{W2}.type": "lids"},
        f"{W2}.type",
        "'lids' is not a workstation type (expected one of back_cover, drill, fuses, lid)",
    ),
    ({f"{W1}.id": "fuses_cell"}, f"{W1}.id", "'fuses_cell' is used by an earlier workstation"),
    ({f"{W0}.id": "polybot02"}, f"{W0}.id", "is also a carrier id"),
    ({f"{W0}.id": "Fuses Cell"}, f"{W0}.id", "is not an id"),
    ({f"{W0}.x": 12.0}, f"{W0}.x", "is off the map"),
    ({f"{W0}.y": -1.0}, f"{W0}.y", "is off the map"),
    ({"start.x": 20.0}, "start.x", "is off the map"),
    ({f"{W0}.y": 3.5}, W0, "overlaps a wall or unknown space"),
    ({f"{W0}.x": 9.2}, W0, "leaves the map"),
    ({f"{W1}.x": 6.5}, W1, "overlaps that of fuses_cell"),
    ({f"{W0}.x": 8.7, f"{W0}.heading": 0.0}, W0, "the exit of fuses_cell"),
    ({"start.y": 0.3}, "start", "within 0.22 m of a wall"),
    ({"start.x": 2.5, "start.y": 2.6}, "start", "0.00 m from the footprint of lid_cell"),
    ({"start.x": 3.3, "start.y": 1.75}, "start", "from queue point 2 of lid_cell"),
    (
        {f"{W2}.queue_side": "left", f"{W3}.queue_side": "right"},
        f"{W3}.queue_side",
        "0.00 m from queue point 0 of lid_cell",
    ),
    ({f"{W0}.queue_side": "right"}, f"{W0}.queue_side", "within 0.22 m of a wall"),
    ({f"{W0}.queue_side": "up"}, f"{W0}.queue_side", "'up' is not 'left' or 'right'"),
    ({"carriers.count": 0}, "carriers.count", "0 carriers cannot run a floor (need 1+)"),
    ({"carriers.count": -2}, "carriers.count", "-2 carriers cannot run a floor"),
    ({"carriers.count": 2.5}, "carriers.count", "2.5 is not a whole number"),
    ({"carriers.count": "five"}, "carriers.count", "'five' is not a whole number"),
    ({f"{W0}.x": "7.0"}, f"{W0}.x", "'7.0' is not a number"),
    ({f"{W3}.heading": True}, f"{W3}.heading", "True is not a number"),
    ({"start.theta": math.nan}, "start.theta", "nan is not a finite number"),
    ({"processing.drill": 0.0}, "processing.drill", "is not a positive time"),
    ({"processing.drill": "slow"}, "processing.drill", "'slow' is not a number"),
    ({"start.theta": ...}, "start.theta", "is missing"),
    ({f"{W0}.type": ...}, f"{W0}.type", "is missing"),
    ({"name": ...}, "name", "is missing"),
    ({"workstations": []}, "workstations", "needs at least one"),
    ({"start": 3}, "start", "is not a table"),
    ({"floor": "no/such/map.yaml"}, "floor", "cannot read the map YAML"),
]


@pytest.mark.parametrize(("changes", "field", "says"), BAD, ids=[",".join(b[0]) for b in BAD])
def test_bad_scenario(tmp_path: Path, changes: dict[str, Any], field: str, says: str) -> None:
    message = refused(tmp_path, edit(changes))
    assert message.startswith(f"lab.toml: {field}: "), message
    assert says in message


def test_not_toml(tmp_path: Path) -> None:
    assert refused(tmp_path, "name = \n").startswith("lab.toml: is not valid TOML")


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read the scenario"):
        load_scenario(tmp_path / "none.toml")


def test_unknown_shipped_name() -> None:
    with pytest.raises(ConfigError, match=r"no shipped scenario is named 'labs' \(shipped: lab"):
        load_scenario("labs")


def test_params_are_kept_and_read_only(tmp_path: Path) -> None:
    doc = lab_doc()
    text = dump({k: v for k, v in doc.items() if k != "params"})
    text += "[params.queue]\ngain = 0.5\npoints = [1, 2]\n"
    (tmp_path / "lab.toml").write_text(text)
    params = load_scenario(tmp_path / "lab.toml").params
    assert params["queue"]["gain"] == 0.5
    assert params["queue"]["points"] == (1, 2)
    with pytest.raises(TypeError):
        params["queue"]["gain"] = 1.0
