"""`RunMetadata`: the typed `spice.run` record, one encode and one decode."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from spice.errors import LogError
from spice.log import RunMetadata

_TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=20)


@given(
    run_id=_TEXT.filter(bool),
    carriers=st.none() | st.integers(0, 10**6),
    seed=st.none() | st.integers(0, 2**63),
    duration=st.none() | st.floats(0, 1e6, allow_nan=False),
    inputs=st.none() | st.lists(st.text("abc_", min_size=1, max_size=8), max_size=4).map(tuple),
    fork=st.none() | st.integers(0, 10**12),
    extra=st.dictionaries(st.text("xyz", min_size=1, max_size=5), _TEXT, max_size=3),
    strategy=st.none() | _TEXT,
)
def test_a_record_decodes_to_what_was_encoded(
    run_id: str,
    carriers: int | None,
    seed: int | None,
    duration: float | None,
    inputs: tuple[str, ...] | None,
    fork: int | None,
    extra: dict[str, str],
    strategy: str | None,
) -> None:
    meta = RunMetadata(
        run_id=run_id,
        strategy=strategy,
        carriers=carriers,
        seed=seed,
        duration_s=duration,
        inputs=inputs,
        fork_ns=fork,
        extra=extra,
    )
    record = meta.encode()
    assert all(isinstance(v, str) for v in record.values())
    assert RunMetadata.decode(record) == meta
    assert RunMetadata.decode(record).encode() == record


def test_the_keys_come_in_the_order_the_logs_have_always_had() -> None:
    """A simulated run's record, then a counterfactual's: the order is part of the file."""
    sim = RunMetadata(
        run_id="r", scenario="lab", strategy="stap", queues="static", allocator="nearest",
        carriers=5, seed=1, duration_s=600.0, inputs=("operator", "faults"), config="{}",
        spice_version="0.1.0", created_at="t",
    )  # fmt: skip
    assert list(sim.encode()) == [
        "run_id", "scenario", "strategy", "queues", "allocator", "carriers", "seed",
        "duration_s", "inputs", "config", "spice_version", "created_at",
    ]  # fmt: skip
    assert sim.encode()["duration_s"] == "600.0" and sim.encode()["inputs"] == "operator,faults"
    child = RunMetadata(
        run_id="c", created_at="t", parent_run="r", parent_digest="d", parent_file="f",
        swapped="{}", fork_ns=3, parent_config="{}",
    )  # fmt: skip
    assert list(child.encode()) == [
        "run_id", "created_at", "parent_run", "parent_digest", "parent_file", "swapped",
        "fork_ns", "parent_config",
    ]  # fmt: skip


def test_a_log_without_inputs_took_the_operator_and_faults_as_its_inputs() -> None:
    assert RunMetadata.decode({}).source_inputs == {"operator", "faults"}
    assert RunMetadata.decode({"inputs": "tf,polybot03"}).source_inputs == {"tf", "polybot03"}
    assert RunMetadata.decode({"inputs": ""}).source_inputs == frozenset()


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("carriers", "five", "an integer"),
        ("duration_s", "nan", "a finite number"),
        ("fork_ns", "1.5", "an integer"),
    ],
)
def test_a_value_of_the_wrong_type_names_the_log_and_the_key(
    key: str, value: str, expected: str
) -> None:
    with pytest.raises(LogError, match=rf"run\.mcap: metadata spice\.run\.{key} = .*{expected}"):
        RunMetadata.decode({"run_id": "r", key: value}, "run.mcap")


def test_the_origin_is_real_for_an_import_and_refused_when_unknown() -> None:
    assert RunMetadata.decode({}).run_origin() == "sim"
    assert RunMetadata.decode({"imported_from": "/bags/b"}).run_origin() == "real"
    with pytest.raises(LogError, match="origin='robot'"):
        RunMetadata.decode({"origin": "robot"}).run_origin("run.mcap")
