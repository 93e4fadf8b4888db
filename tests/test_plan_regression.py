"""The planner plans exactly what it planned when the cases were recorded (``plan_regression.py``): same steps,
same cost to the last bit, same expansions, same errors. Speed-ups of the search must keep every plan."""

from __future__ import annotations

import json

import pytest
from plan_regression import RECORDED, cases, outcome


@pytest.fixture(scope="module")
def recorded() -> dict:
    return json.loads(RECORDED.read_text())


def test_every_recorded_plan_is_planned_again_exactly(recorded):
    replanned = {case.name: outcome(case) for case in cases()}
    assert replanned.keys() == recorded.keys()
    differ = [name for name in recorded if replanned[name] != recorded[name]]
    assert not differ, f"{len(differ)} of {len(recorded)} plans changed, e.g. {differ[0]}: {replanned[differ[0]]}"
