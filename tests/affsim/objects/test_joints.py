"""Joints of articulated objects: the families' kinematic trees, posing a joint, bad joints."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from affsim.objects import make_object
from affsim.objects.joints import Joint, pose_joint
from affsim.objects.labeled import LabeledObject

ARTICULATED = {"Dishwasher": "door", "Door": "leaf", "Laptop": "lid", "Microwave": "door", "TrashCan": "lid"}


def _verts(obj: LabeledObject, names) -> np.ndarray:
    return np.concatenate([obj.part(n).mesh.vertices for n in names])


@pytest.mark.parametrize("category", sorted(ARTICULATED))
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_posing_a_joint_moves_its_link_rigidly_and_nothing_else(category: str, seed: int) -> None:
    obj = make_object(category, seed)
    if not obj.joints:  # a swing-top bin: its flap is one mesh with the hood
        assert obj.params["variant"].startswith("swing")
        return
    (joint,) = obj.joints
    assert joint.name == ARTICULATED[category] and joint.range[0] <= joint.value <= joint.range[1]
    q = joint.range[1] if joint.value < np.mean(joint.range) else joint.range[0]
    posed = pose_joint(obj, joint.name, q)
    assert posed.joints[0].value == q and obj.joints[0].value == joint.value  # obj untouched
    for part, moved in zip(obj.parts, posed.parts, strict=True):
        a, b = part.mesh.vertices, moved.mesh.vertices
        if part.name not in joint.parts:
            assert moved is part
            continue
        assert not np.allclose(a, b)
        # a hinge keeps every point's distance to its axis and its place along it
        rel_a, rel_b = a - joint.anchor, b - joint.anchor
        assert np.allclose(rel_a @ joint.axis, rel_b @ joint.axis, atol=1e-9)
        assert np.allclose(np.linalg.norm(np.cross(rel_a, joint.axis), axis=1),
                           np.linalg.norm(np.cross(rel_b, joint.axis), axis=1), atol=1e-9)  # fmt: skip
        for piece, moved_piece in zip(part.pieces, moved.pieces, strict=True):
            m = joint.transform(q)
            assert np.allclose(moved_piece.vertices, piece.vertices @ m[:3, :3].T + m[:3, 3])
        assert np.array_equal(moved.mesh.faces, part.mesh.faces) and moved.affordances == part.affordances
    back = pose_joint(posed, joint.name, joint.value)
    assert np.allclose(_verts(back, joint.parts), _verts(obj, joint.parts), atol=1e-9)
    assert np.array_equal(posed.part_label_matrix, obj.part_label_matrix)


def test_shut_doors_and_lids_close_over_their_base() -> None:
    mw = make_object("Microwave", 0)  # drawn open
    assert mw.joints[0].value > 0.3
    shut = pose_joint(mw, "door", 0.0)
    body_front = mw.part("body").mesh.vertices[:, 1].min()
    door = shut.part("door").mesh.vertices
    assert door[:, 1].max() <= body_front + 0.005  # the shut door lies in front of the case
    assert np.ptp(door[:, 0]) > 0.3  # across the cavity, not edge-on
    laptop = make_object("Laptop", 0)
    base = _verts(laptop, [p for p in laptop.part_names if p not in ("lid", "screen")])
    lid = _verts(pose_joint(laptop, "lid", 0.0), ["lid", "screen"])
    assert lid[:, 2].max() < base[:, 2].max() + 0.01  # flat over the base
    assert lid[:, 1].min() > base[:, 1].min() - 0.01 and lid[:, 1].max() < base[:, 1].max() + 0.01


def test_a_door_leaf_swings_clear_of_its_frame_and_a_dishwasher_door_drops_level() -> None:
    door = make_object("Door", 0)
    (leaf,) = door.joints
    assert leaf.value == 0.0 and set(leaf.parts) >= {"panel", "handle"}
    frame = [trimesh.Trimesh(p.vertices, p.faces) for p in door.part("frame").pieces]
    shut = door.part("panel").mesh.vertices
    for q in np.linspace(0.2, leaf.range[1], 4):
        panel = pose_joint(door, "leaf", q).part("panel").mesh.vertices
        assert not any(piece.contains(panel).any() for piece in frame)
        assert panel[:, 1].mean() < shut[:, 1].mean() - 0.05  # away from the stop strip (-y)
    dw = make_object("Dishwasher", 0)
    level = pose_joint(dw, "door", np.pi / 2).part("door").mesh.vertices
    assert np.ptp(level[:, 2]) < 0.1 and level[:, 1].min() < dw.part("body").mesh.vertices[:, 1].min() - 0.4


def test_static_objects_have_no_joints_and_say_so() -> None:
    mug = make_object("Mug", 0)
    assert mug.joints == ()
    with pytest.raises(ValueError, match="static object"):
        pose_joint(mug, "lid", 0.5)
    with pytest.raises(ValueError, match=r"no joint 'drawer'.*\['door'\]"):
        pose_joint(make_object("Microwave", 0), "drawer", 0.5)
    with pytest.raises(ValueError, match=r"outside its range \[0.0, 1.9\] rad"):
        pose_joint(make_object("Microwave", 0), "door", 2.5)


def _hinge(**kw) -> Joint:
    args = dict(name="door", kind="hinge", parts=("door",), axis=(0, 0, 1), anchor=(0, 0, 0), range=(0.0, 1.0))
    return Joint(**{**args, **kw})


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"range": (0.5, 0.5)}, "lo < hi"),
        ({"kind": "ball"}, "kind must be one of"),
        ({"axis": (0, 0, 0)}, "axis must not be zero"),
        ({"axis": (0, float("nan"), 1)}, "axis must be 3 finite numbers"),
        ({"value": 1.5}, r"value 1.5 is outside its range"),
        ({"parts": ()}, "at least one part"),
        ({"damping": -1.0}, "damping must be >= 0"),
    ],
)
def test_bad_joints_are_refused_with_the_reason(kw, match) -> None:
    with pytest.raises(ValueError, match=match):
        _hinge(**kw)


def test_joints_must_fit_the_objects_parts() -> None:
    mw = make_object("Microwave", 0)
    with pytest.raises(ValueError, match="moves part 'lid', which the object lacks"):
        LabeledObject(mw.category, mw.seed, mw.parts, mw.params, (_hinge(parts=("lid",)),))
    with pytest.raises(ValueError, match="part 'door' is on two joints"):
        LabeledObject(mw.category, mw.seed, mw.parts, mw.params, (_hinge(), _hinge(name="other")))
    with pytest.raises(ValueError, match="needs a base"):
        LabeledObject(mw.category, mw.seed, mw.parts, mw.params, (_hinge(parts=mw.part_names),))


def test_a_slide_moves_along_its_axis() -> None:
    slide = Joint("drawer", "slide", ("door",), axis=(0, -2, 0), anchor=(0, 0, 0), range=(0.0, 0.3))
    assert np.allclose(slide.axis, [0, -1, 0])
    assert np.allclose(slide.transform(0.2)[:3, 3], [0, -0.2, 0]) and np.allclose(slide.transform(0.2)[:3, :3], np.eye(3))
