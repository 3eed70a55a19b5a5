"""The product variants of the use case as trees of processing steps (report 3.1).

A product is a sequence of stages; the steps within one stage may be done in
any order, which is how the report's tree with alternative branches (fuses
and drill in either order) reads. A carrier asks for a workstation of any
type still open in its current stage, so identical products may take
different routes.

The report's task allocator ended the fourth variant after its third step (a
bug noted in 5.3); here every variant ends with the back cover, unless the lab
profile's defect `fourth_variant_three_steps` asks for the bug.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["STEP_TYPES", "VARIANTS", "Product", "variant"]

#: The workstation types, one per processing step.
STEP_TYPES = ("lid", "fuses", "drill", "back_cover")

Stages = tuple[tuple[str, ...], ...]


@dataclass(frozen=True, slots=True)
class Product:
    """A product in the making: its stages and the steps done so far, in order."""

    variant: str
    stages: Stages
    done: tuple[str, ...] = ()

    def options(self) -> tuple[str, ...]:
        """The step types that may be done next (sorted), or () when finished."""
        done = set(self.done)
        for stage in self.stages:
            open_steps = tuple(sorted(s for s in stage if s not in done))
            if open_steps:
                return open_steps
        return ()

    def finished(self) -> bool:
        """Whether every step of every stage is done."""
        return not self.options()

    def with_done(self, step: str) -> Product:
        """The product after `step`, which must be one of `options()`."""
        if step not in self.options():
            raise ValueError(f"{step!r} is not a next step of {self.variant} after {self.done}")
        return Product(self.variant, self.stages, (*self.done, step))


#: The four tasks of report 3.1, in the order the task allocator cycles them.
VARIANTS: dict[str, Stages] = {
    "lid+back_cover": (("lid",), ("back_cover",)),
    "lid+fuses+back_cover": (("lid",), ("fuses",), ("back_cover",)),
    "lid+drill+back_cover": (("lid",), ("drill",), ("back_cover",)),
    "lid+fuses+drill+back_cover": (("lid",), ("drill", "fuses"), ("back_cover",)),
}


def variant(index: int, *, fourth_ends_early: bool = False) -> tuple[str, Stages]:
    """The name and stages of the `index`-th task the allocator hands out (cycling).

    With `fourth_ends_early` the fourth variant keeps its name but ends after
    its third step, before the back cover: the lab's allocator bug (report 5.3).
    """
    names = list(VARIANTS)
    k = index % len(names)
    name = names[k]
    stages = VARIANTS[name]
    if fourth_ends_early and k == 3:
        stages = stages[:-1]
    return name, stages
