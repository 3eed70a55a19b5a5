"""Product trees with alternatives (report 3.1)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from spice.production.products import STEP_TYPES, VARIANTS, Product, variant


def test_the_fourth_variant_has_all_four_steps_fuses_and_drill_in_either_order() -> None:
    name, stages = variant(3)
    p = Product(name, stages)
    assert p.options() == ("lid",)
    p = p.with_done("lid")
    assert p.options() == ("drill", "fuses")
    for first, second in (("drill", "fuses"), ("fuses", "drill")):
        q = p.with_done(first)
        assert q.options() == (second,)
        q = q.with_done(second)
        assert q.options() == ("back_cover",)
        assert q.with_done("back_cover").finished()


def test_a_step_out_of_order_is_refused() -> None:
    p = Product(*variant(1))
    with pytest.raises(ValueError, match="not a next step"):
        p.with_done("back_cover")


@given(st.integers(0, 1000), st.randoms())
def test_every_route_through_a_variant_ends_with_the_back_cover(index: int, rnd: object) -> None:
    name, stages = variant(index)
    assert name == list(VARIANTS)[index % 4]
    p = Product(name, stages)
    while not p.finished():
        p = p.with_done(rnd.choice(p.options()))  # type: ignore[attr-defined]
    assert p.done[0] == "lid" and p.done[-1] == "back_cover"
    assert set(p.done) <= set(STEP_TYPES) and len(p.done) == len(set(p.done))
