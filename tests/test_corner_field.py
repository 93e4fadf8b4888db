"""The corner field: its steps stay inside the open cells, and divided by its overstatement it never exceeds the
straight line between two corners that see each other through open cells (the lemma its bound rests on)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mplog.planning.corner_field import CORNER_FIELD_OVERSTATEMENT, corner_field


def test_corner_field_steps_along_open_cells_only():
    open_cells = np.ones((6, 8), dtype=bool)
    open_cells[:, 4] = False  # a closed column of cells: corners on either side stay joined only along it
    open_cells[5, 4] = True  # ...through the top cell
    sources = np.zeros((7, 9), dtype=bool)
    sources[0, 0] = True
    field = corner_field(open_cells, sources, 0.1)
    assert field[0, 0] == 0.0
    assert field[3, 3] == pytest.approx(0.3 * math.sqrt(2))
    assert field[0, 4] == pytest.approx(0.4)  # the side of closed cell (0, 4) still borders open cell (0, 3)
    assert field[1, 2] == pytest.approx(0.1 * math.sqrt(5))  # a (2, 1) move across cells (0, 0), (0, 1)
    assert field[1, 3] == pytest.approx(0.1 * math.sqrt(10))  # a (3, 1) move across cells (0, 0) .. (0, 2)
    # Past the closed column only over its top cell: up to corner (5, 4) by a (2, 1) move and three diagonals,
    # along its side, down to (0, 6) by a (3, 1) move and two sides.
    assert field[0, 6] == pytest.approx(0.1 * (math.sqrt(5) + 3 * math.sqrt(2) + 1 + math.sqrt(10) + 2))
    assert np.isfinite(field).all()
    open_cells[5, 4] = False
    assert np.isinf(corner_field(open_cells, sources, 0.1)[0, 6])


def test_long_moves_need_every_cell_they_cross_open():
    open_cells = np.ones((2, 3), dtype=bool)
    sources = np.zeros((3, 4), dtype=bool)
    sources[0, 0] = True
    assert corner_field(open_cells, sources, 1.0)[1, 3] == pytest.approx(math.sqrt(10))
    open_cells[0, 2] = False  # the (3, 1) move would cross it: a (2, 1) move and the side under cell (1, 2)
    assert corner_field(open_cells, sources, 1.0)[1, 3] == pytest.approx(math.sqrt(5) + 1)
    open_cells[0, 1] = False
    assert corner_field(open_cells, sources, 1.0)[1, 3] == pytest.approx(math.sqrt(2) + 2)


def _sees(open_cells: np.ndarray, p: np.ndarray, q: np.ndarray) -> bool:
    """Whether the segment between corners p and q ((row, col)) lies in the union of the open cells (closed
    squares): every point of it, sampled finely, in some open cell."""
    rows, cols = open_cells.shape
    for t in np.linspace(0.0, 1.0, 400):
        y, x = p + t * (q - p)
        cells = {(math.floor(y + dy), math.floor(x + dx)) for dy in (-1e-9, 1e-9) for dx in (-1e-9, 1e-9)}
        if not any(0 <= r < rows and 0 <= c < cols and open_cells[r, c] for r, c in cells):
            return False
    return True


def test_field_over_its_overstatement_never_exceeds_a_straight_line_through_open_cells():
    rng = np.random.default_rng(3)
    checked, tight = 0, 0.0
    for _ in range(60):
        open_cells = rng.random((12, 12)) < 0.8
        q = rng.integers(0, 13, 2)
        sources = np.zeros((13, 13), dtype=bool)
        sources[tuple(q)] = True
        field = corner_field(open_cells, sources, 1.0)
        for p in rng.integers(0, 13, (15, 2)):
            if not _sees(open_cells, p.astype(float), q.astype(float)):
                continue
            line = float(np.hypot(*(p - q)))
            assert line - 1e-9 <= field[tuple(p)] <= CORNER_FIELD_OVERSTATEMENT * line + 1e-9
            checked += 1
            tight = max(tight, field[tuple(p)] / max(line, 1e-9))
    assert checked > 100
    assert tight > 1.005  # the cases reach angles where the steps are longer than the line
