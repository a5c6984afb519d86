"""Refrigerator and StorageFurniture joints: a hinge per door, a slide per drawer, on own parts."""

from __future__ import annotations

import re
from functools import cache

import numpy as np
import pytest

from affsim.objects import family, make_object
from affsim.objects.joints import pose_joint
from affsim.objects.labeled import LabeledObject

# Two seeds of every variant (found by drawing seeds 0..149; test_the_seeds_cover_every_variant
# keeps the list honest), the first of each also in the sampling tests.
SEEDS = {
    "Refrigerator": (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14, 15, 16, 18, 19, 21, 23, 24, 25,
                     27, 28, 30, 37, 46, 55, 62, 69, 73, 115),
    "StorageFurniture": (0, 1, 2, 3, 4, 5, 7, 8, 10, 11, 13, 14, 16, 17, 18, 19, 20, 21, 23, 24,
                         25, 26, 27, 29, 30, 36, 37, 39, 40, 44, 45, 48, 54, 55, 56, 61, 69, 75,
                         77, 140),
}  # fmt: skip
BASE = {"Refrigerator": "body", "StorageFurniture": "carcass"}
# The part whose front face is the cabinet's front plane (the doors close onto it).
FRONT_PLANE = {"Refrigerator": "liner", "StorageFurniture": "carcass"}
# The part tables before the doors and drawers became links: every new part carries
# what the part it was cut from carried.
OLD_TABLE = {
    "doors": {"open"}, "handles": {"open"}, "drawers": {"open"}, "bins": {"contain"},
    "drawer_boxes": {"contain"}, "liner": {"contain"}, "shelves": {"contain"},
    "crisper": {"contain"}, "interior": {"contain"}, "body": set(), "carcass": set(), "base": set(),
}  # fmt: skip
OLD_NAME = {"door": "doors", "door_handle": "handles", "door_bins": "bins", "drawer": "drawers",
            "drawer_handle": "handles", "drawer_box": "drawer_boxes"}  # fmt: skip
CASES = [(c, s) for c, seeds in SEEDS.items() for s in seeds]
FLUSH = 0.003  # m: a shut front's back face lies this close to the front plane


@cache
def _obj(category: str, seed: int) -> LabeledObject:
    return make_object(category, seed)


@cache
def _shut(category: str, seed: int) -> LabeledObject:
    obj = _obj(category, seed)
    for j in obj.joints:
        obj = pose_joint(obj, j.name, j.rest)
    return obj


def _first_of_each_variant() -> list[tuple[str, int]]:
    out, seen = [], set()
    for c, s in CASES:
        if (c, _obj(c, s).params["variant"]) not in seen:
            seen.add((c, _obj(c, s).params["variant"]))
            out.append((c, s))
    return out


def _link(name: str) -> tuple[str, ...]:
    k = name.rsplit("_", 1)[1]
    if name.startswith("door"):
        return (name, f"door_handle_{k}", f"door_bins_{k}")
    return (name, f"drawer_handle_{k}", f"drawer_box_{k}")


def _front_plane(obj: LabeledObject) -> float:
    return float(obj.part(FRONT_PLANE[obj.category]).mesh.vertices[:, 1].min())


def test_the_seeds_cover_every_variant() -> None:
    for category, seeds in SEEDS.items():
        drawn = [_obj(category, s).params["variant"] for s in seeds]
        assert {v: drawn.count(v) for v in drawn} == dict.fromkeys(family(category).variants, 2)


@pytest.mark.parametrize(("category", "seed"), CASES)
def test_every_door_and_drawer_is_a_joint_on_its_own_parts(category: str, seed: int) -> None:
    obj = _obj(category, seed)
    fronts = [p for p in obj.part_names if re.fullmatch(r"(door|drawer)_\d+", p)]
    names = [j.name for j in obj.joints]
    assert fronts and sorted(names) == sorted(fronts)  # a joint per door and drawer, named so
    moving = {p for j in obj.joints for p in j.parts}
    assert BASE[category] not in moving and set(obj.part_names) - moving >= {BASE[category]}
    for j in obj.joints:
        assert j.parts == tuple(p for p in _link(j.name) if p in obj.part_names)
        assert len(j.parts) == (3 if category == "Refrigerator" or j.kind == "slide" else 2)
        assert j.rest == 0.0 and j.range[0] == 0.0
        if j.name.startswith("door"):
            assert j.kind == "hinge" and abs(j.axis[2]) == 1.0 and j.range == (0.0, 1.9)
            drawn = obj.params.get(f"door_angle_{j.name[-1]}", 0.0)  # fridges draw doors open
            assert j.value == pytest.approx(drawn)
        else:
            assert j.kind == "slide" and np.allclose(j.axis, [0.0, -1.0, 0.0]) and j.value == 0.0
            box_depth = np.ptp(obj.part(j.parts[2]).mesh.vertices[:, 1])
            assert j.range[1] == pytest.approx(0.8 * box_depth)
    # every moving thing is on a link: no door, handle, bin or drawer is left on the base
    assert not [p for p in set(obj.part_names) - moving if re.match(r"(door|drawer)", p)]
    assert list(obj.part_names) == [p for p in family(category).parts if p in obj.part_names]


@pytest.mark.parametrize(("category", "seed"), CASES)
def test_posing_a_joint_moves_its_own_parts_rigidly(category: str, seed: int) -> None:
    obj = _obj(category, seed)
    for j in obj.joints:
        q = 0.5 * (j.range[0] + j.range[1])
        posed = pose_joint(obj, j.name, q)
        m = j.transform(q)
        for part, moved in zip(obj.parts, posed.parts, strict=True):
            if part.name not in j.parts:
                assert moved is part
                continue
            want = part.mesh.vertices @ m[:3, :3].T + m[:3, 3]
            assert np.allclose(moved.mesh.vertices, want, atol=1e-9)
            for piece, moved_piece in zip(part.pieces, moved.pieces, strict=True):
                assert np.allclose(moved_piece.vertices, piece.vertices @ m[:3, :3].T + m[:3, 3])
        if j.kind == "slide":
            assert np.allclose(m[:3, :3], np.eye(3))
            assert np.allclose(m[:3, 3], (q - j.value) * j.axis)
        else:  # about a vertical line on the hinge edge: heights and axis distances keep
            a = obj.part(j.name).mesh.vertices - j.anchor
            b = posed.part(j.name).mesh.vertices - j.anchor
            assert np.allclose(a[:, 2], b[:, 2]) and np.allclose(
                np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1])
            )
            assert np.hypot(a[:, 0], a[:, 1]).min() < 0.01  # on the door's hinge edge


def _depth_inside(points: np.ndarray, piece) -> np.ndarray:
    """How deep each point lies inside a convex piece (negative outside)."""
    off = points[:, None, :] - piece.triangles_center[None]
    return -np.einsum("pfk,fk->pf", off, piece.face_normals).max(axis=1)


@pytest.mark.parametrize(("category", "seed"), CASES)
def test_shut_fronts_close_flush_on_the_front_plane(category: str, seed: int) -> None:
    shut = _shut(category, seed)
    plane = _front_plane(shut)
    base = shut.part(BASE[category]).mesh.bounds
    for j in shut.joints:
        front = shut.part(j.name).mesh.vertices
        assert abs(front[:, 1].max() - plane) < FLUSH, j.name  # its back face on the plane
        assert 0.01 < plane - front[:, 1].min() < 0.08, j.name  # a board or door in front of it
        assert front[:, 0].min() >= base[0][0] - 1e-6 and front[:, 0].max() <= base[1][0] + 1e-6
        assert front[:, 2].max() <= base[1][2] + 1e-6 and np.ptp(front[:, 0]) > 0.15
    # Nothing that moves lies inside the base, beyond the few-mm skins where panels meet.
    # Pieces under 4 cm in every extent are the fridge's hinge pins (6 mm into the door's
    # edge, as on a real hinge) and its feet.
    moving = {p for j in shut.joints for p in j.parts}
    fixed = [p for p in shut.parts if p.name not in moving]
    pieces = [q for p in fixed for q in p.pieces if q.extents.max() > 0.04]
    for part in (p for p in shut.parts if p.name in moving):
        pts = np.concatenate([part.mesh.vertices, part.mesh.triangles_center])
        for q in pieces:
            near = np.all((pts > q.bounds[0]) & (pts < q.bounds[1]), axis=1)
            if near.any():
                assert _depth_inside(pts[near], q).max() < 0.0015, (part.name, q.bounds)


@pytest.mark.parametrize(("category", "seed"), CASES)
def test_the_top_of_a_range_opens(category: str, seed: int) -> None:
    shut = _shut(category, seed)
    plane = _front_plane(shut)
    for j in shut.joints:
        opened = pose_joint(shut, j.name, j.range[1])
        front = opened.part(j.name).mesh.vertices
        if j.kind == "hinge":  # the free edge swings out in front of the cabinet
            rel = shut.part(j.name).mesh.vertices - j.anchor
            free = np.hypot(rel[:, 0], rel[:, 1]).argmax()
            assert front[free, 1] < plane - 0.2, j.name
        else:  # pulled out of the front, its box's back still behind the front plane
            assert np.allclose(front - shut.part(j.name).mesh.vertices, [0.0, -j.range[1], 0.0])
            assert front[:, 1].min() < plane - 0.2
            assert opened.part(j.parts[2]).mesh.vertices[:, 1].max() > plane + 0.02


@pytest.mark.parametrize(("category", "seed"), _first_of_each_variant())
def test_labels_per_point_stay_those_of_the_part_tables(category: str, seed: int) -> None:
    obj, shut = _obj(category, seed), _shut(category, seed)
    for p in obj.parts:
        kind = re.sub(r"_\d+$", "", p.name)
        assert set(p.affordances) == OLD_TABLE[OLD_NAME.get(kind, kind)], p.name
    a = obj.sample_points(2048, np.random.default_rng(0))
    b = shut.sample_points(2048, np.random.default_rng(0))
    for s, o in ((a, obj), (b, shut)):
        assert np.array_equal(s.labels, o.part_label_matrix[s.part_ids])
    assert np.array_equal(obj.part_label_matrix, shut.part_label_matrix)
    if all(j.value == j.rest for j in obj.joints):  # drawn shut: posing shut changes nothing
        assert np.array_equal(a.xyz, b.xyz) and np.array_equal(a.labels, b.labels)
    else:  # the same share of the surface carries each affordance, open or shut
        assert np.abs(a.labels.mean(axis=0) - b.labels.mean(axis=0)).max() < 0.05
