"""Fixtures of the simulation tests (helpers live in sim_fixtures.py)."""

from __future__ import annotations

import numpy as np
import pytest
from sim_fixtures import two_part_box

from affsim.objects import make_object
from affsim.sim.scene import Scene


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
