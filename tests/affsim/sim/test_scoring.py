"""Success predicates and intervals, on hand-made outcomes."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.sim.primitives import Contact, GraspResult, TouchResult
from affsim.sim.scoring import contacts_in_region, score_grasp, score_touch, wilson_interval


def _c(affs: tuple[str, ...], finger: int) -> Contact:
    return Contact(np.zeros(3), 0, "part", affs, finger)


def _grasp(success: bool, contacts: tuple[Contact, ...]) -> GraspResult:
    return GraspResult(success, success, success, 0.1 if success else 0.0, contacts, contacts, {})


def test_grasp_success_needs_physics_and_region() -> None:
    both_in = (_c(("grasp",), 0), _c(("grasp",), 1))
    assert score_grasp(_grasp(True, both_in), "grasp").success
    one_out = (_c(("grasp",), 0), _c(("contain", "wrap_grasp"), 1))
    s = score_grasp(_grasp(True, one_out), "grasp")
    assert not s.success and s.lifted_and_held and s.contacts_in_region == 0.5
    assert not score_grasp(_grasp(False, both_in), "grasp").success
    one_finger = (_c(("grasp",), 0), _c(("grasp",), 0))
    assert not score_grasp(_grasp(True, one_finger), "grasp").success


def test_contacts_in_region_counts() -> None:
    assert contacts_in_region((), "grasp") == 0.0
    cs = (_c(("cut",), 0), _c(("cut", "stab"), 1), _c(("grasp",), 1))
    assert contacts_in_region(cs, "cut") == pytest.approx(2 / 3)
    with pytest.raises(ValueError):
        contacts_in_region(cs, "slicing")


def test_touch_success() -> None:
    hit = TouchResult(True, _c(("cut",), -1), False, 0.1)
    assert score_touch(hit, "cut") and not score_touch(hit, "stab")
    assert not score_touch(TouchResult(False, None, True, 0.1), "cut")


def test_wilson_interval_hand_computed() -> None:
    lo, hi = wilson_interval(45, 50)
    # p = 0.9, n = 50, z = 1.96: (0.7864, 0.9565)
    assert lo == pytest.approx(0.7864, abs=1e-3) and hi == pytest.approx(0.9565, abs=1e-3)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    lo, hi = wilson_interval(10, 10)
    assert hi == 1.0 and lo == pytest.approx(0.7225, abs=1e-3)
