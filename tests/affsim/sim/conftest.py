"""Fixtures of the simulation tests (helpers live in tests/affsim/sim/helpers.py)."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.objects import make_object
from affsim.sim.scene import Scene
from tests.affsim.sim.helpers import two_part_box


@pytest.fixture
def box_scene() -> Scene:
    s = Scene(two_part_box())
    s.place_object(np.zeros(3), 0.0)
    return s


@pytest.fixture
def mug_scene() -> Scene:
    s = Scene(make_object("Mug", 3))
    s.place_object(np.array([0.02, -0.01, 0.0]), 0.4)
    return s
