"""The articulated tasks' motion predicates: how far a joint must move, and which joint moved most."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.sim.scoring import OPEN_MOTION, PUSH_MOTION, joint_motion, required_motion

DEG = np.pi / 180.0


@pytest.mark.parametrize(
    ("kind", "joint_range", "table", "need"),
    [
        ("hinge", (0.0, 1.9), OPEN_MOTION, 30 * DEG),  # a microwave's door: the task's 30 degrees
        ("slide", (0.0, 0.5), OPEN_MOTION, 0.15),  # a deep drawer: 15 cm
        ("hinge", (0.0, 1.9), PUSH_MOTION, 10 * DEG),
        ("slide", (0.0, 0.5), PUSH_MOTION, 0.05),
        # a short range caps it at half the range, so that a joint can meet it at all
        ("hinge", (0.0, 40 * DEG), OPEN_MOTION, 20 * DEG),
        ("slide", (0.0, 0.2), OPEN_MOTION, 0.1),
        ("hinge", (-5 * DEG, 5 * DEG), PUSH_MOTION, 5 * DEG),
        ("slide", (0.1, 0.16), PUSH_MOTION, 0.03),
        # at exactly twice the table's motion the range does not bite
        ("hinge", (0.0, 60 * DEG), OPEN_MOTION, 30 * DEG),
    ],
)
def test_required_motion(kind: str, joint_range, table, need: float) -> None:
    got = required_motion(kind, joint_range, table)
    assert isinstance(got, float)
    assert got == pytest.approx(need, rel=1e-12)
    assert got <= 0.5 * (joint_range[1] - joint_range[0]) + 1e-15


def test_the_tables_are_the_documented_bars() -> None:
    assert OPEN_MOTION == {"hinge": pytest.approx(np.deg2rad(30.0)), "slide": 0.15}
    assert PUSH_MOTION == {"hinge": pytest.approx(np.deg2rad(10.0)), "slide": 0.05}
    for table in (OPEN_MOTION, PUSH_MOTION):
        assert set(table) == {"hinge", "slide"}  # every joint kind of affsim.objects.joints
    assert (
        PUSH_MOTION["hinge"] < OPEN_MOTION["hinge"] and PUSH_MOTION["slide"] < OPEN_MOTION["slide"]
    )


@pytest.mark.parametrize("kind", ["ball", "Hinge", "", "free"])
def test_an_unknown_joint_kind_is_refused_with_the_known_ones(kind: str) -> None:
    with pytest.raises(ValueError, match=r"joint kind must be one of \['hinge', 'slide'\], got "):
        required_motion(kind, (0.0, 1.0), OPEN_MOTION)


def test_opening_only_counts_signed_motion() -> None:
    before = {"a": 0.5, "b": 0.0, "c": 0.2}
    after = {"a": 0.2, "b": 0.1, "c": 0.2}  # a closed by 0.3, b opened by 0.1, c stayed
    assert joint_motion(before, after, ("a", "b", "c"), opening_only=True) == (
        "b",
        pytest.approx(0.1),
    )
    # without the sign the closing joint moved most
    assert joint_motion(before, after, ("a", "b", "c"), opening_only=False) == (
        "a",
        pytest.approx(0.3),
    )


def test_a_closing_joint_scores_negative_when_only_opening_counts() -> None:
    # Open-v0: a door shoved shut moved, but not the way that counts; it must not pass any bar
    name, moved = joint_motion({"door": 0.8}, {"door": 0.3}, ("door",), opening_only=True)
    assert name == "door" and moved == pytest.approx(-0.5)
    assert moved < required_motion("hinge", (0.0, 1.9), OPEN_MOTION)
    name, moved = joint_motion({"door": 0.8}, {"door": 0.3}, ("door",), opening_only=False)
    assert moved == pytest.approx(0.5) and moved >= required_motion(
        "hinge", (0.0, 1.9), PUSH_MOTION
    )


def test_only_the_named_joints_count() -> None:
    # a cabinet whose other door swung wide does not make the asked one count
    before = {"door_0": 0.0, "door_1": 0.0}
    after = {"door_0": 0.05, "door_1": 1.5}
    assert joint_motion(before, after, ("door_0",), opening_only=True) == (
        "door_0",
        pytest.approx(0.05),
    )
    assert joint_motion(before, after, ("door_0", "door_1"), opening_only=True)[0] == "door_1"
    name, moved = joint_motion(before, after, ("door_0",), opening_only=False)
    assert isinstance(moved, float) and name == "door_0"


def test_no_names_is_no_motion() -> None:
    assert joint_motion({"door": 0.0}, {"door": 1.0}, (), opening_only=True) == ("", 0.0)
    assert joint_motion({}, {}, (), opening_only=False) == ("", 0.0)


def test_a_name_missing_from_the_values_is_a_key_error() -> None:
    # the env passes the region's joints, all simulated: a missing one is a caller's bug, loud
    with pytest.raises(KeyError):
        joint_motion({"door": 0.0}, {"door": 0.2}, ("lid",), opening_only=True)
