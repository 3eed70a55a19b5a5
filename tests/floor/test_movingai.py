"""MovingAI benchmark grids as occupancy maps, and their errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spice.errors import ConfigError
from spice.floor import FREE, OCCUPIED, load_map, load_movingai
from spice.traffic import conflicts
from spice.traffic.stap.rolling import solve_rolling

_MAP = """type octile
height 3
width 5
map
..@..
.TT.S
G...W
"""


def _write(tmp_path: Path, text: str, name: str = "room.map") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="ascii")
    return path


def test_cells_become_squares_of_half_a_metre_with_the_first_line_on_top(tmp_path: Path) -> None:
    omap = load_map(_write(tmp_path, _MAP))
    assert omap.resolution == 0.05 and omap.shape == (30, 50)
    # The first line is the top row: '@' at its third cell, x 1.0-1.5 m, y 1.0-1.5 m.
    assert not omap.is_free(1.25, 1.25) and omap.is_free(0.25, 1.25)
    assert not omap.is_free(0.75, 0.75) and not omap.is_free(2.25, 0.25)  # a tree, water
    assert omap.is_free(0.25, 0.25) and omap.is_free(2.25, 0.75)  # G and S are ground
    coarse = load_movingai(_write(tmp_path, _MAP), cell_m=0.5, resolution=0.5)
    expected = np.array([[0, 0, 0, 0, 1], [0, 1, 1, 0, 0], [0, 0, 1, 0, 0]], dtype=bool)
    assert np.array_equal(coarse.data == OCCUPIED, expected)
    assert set(np.unique(omap.data)) == {FREE, OCCUPIED}


def test_a_benchmark_grid_is_planned_on_cell_for_cell(tmp_path: Path) -> None:
    rows = ["." * 8] * 3 + ["..@@@@.."] + ["." * 8] * 4
    text = "type octile\nheight 8\nwidth 8\nmap\n" + "\n".join(rows) + "\n"
    omap = load_movingai(_write(tmp_path, text), resolution=0.5)
    blocked = (omap.data == OCCUPIED)[::-1]  # back to the file's row order
    starts, goals = [(0, 0), (7, 7), (0, 7)], [(7, 0), (0, 7), (7, 3)]
    result = solve_rolling(blocked, starts, goals)
    assert result.reached == 3
    assert conflicts(result.plans, blocked=blocked) == []


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("type octile\nheight 2\nwidth 2\n..\n..\n", "line 4: '..' is not a header line"),
        ("type octile\nheight 2\nwidth 2\n", "has no 'map' line"),
        ("type octile\nheight two\nwidth 2\nmap\n..\n..\n", "height: 'two' is not a positive"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n", "height: 2, but the map has 1 rows"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n...\n", "line 6: 3 cells, expected width 2"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n.x\n", "line 6: 'x' is not a MovingAI terrain"),
    ],
)
def test_a_bad_map_is_one_line_naming_the_file_and_line(
    tmp_path: Path, text: str, message: str
) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError, match=r"room\.map: ") as caught:
        load_map(path)
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_a_missing_file_and_a_cell_size_off_the_pixel_grid(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read the MovingAI map"):
        load_map(tmp_path / "absent.map")
    with pytest.raises(ConfigError, match=r"is not a whole number of 0\.05 m"):
        load_movingai(_write(tmp_path, _MAP), cell_m=0.52)
