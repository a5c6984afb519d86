"""Thin sheets seen from one side: the edge test, the sheet pinch, hats set down crown-down."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from affsim.objects import make_object
from affsim.sim.grasp_pose import GripperSpec
from affsim.sim.normals import sheet_edge
from affsim.sim.planner import GraspPlannerConfig, plan_grasps
from affsim.sim.scene import Scene, SceneConfig

SPEC = GripperSpec()
UP = np.array([0.0, 0.0, 1.0])


def _disc(radius: float, spacing: float = 0.003) -> np.ndarray:
    """(N, 3) a flat grid of points in the unit-normal-z plane within ``radius``."""
    g = np.arange(-radius, radius + 1e-9, spacing)
    xy = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    xy = xy[np.linalg.norm(xy, axis=1) <= radius]
    return np.c_[xy, np.zeros(len(xy))]


def test_sheet_edge_tells_a_free_edge_from_the_middle_of_a_face() -> None:
    face = _disc(0.05)
    centre = face[np.argmin(np.linalg.norm(face, axis=1))]
    rim = face[np.argmax(face[:, 0])]
    assert not sheet_edge(face - centre, UP, 0.015, 0.002)
    assert sheet_edge(face - rim, UP, 0.015, 0.002)
    # A curved surface leaves the plane: a 2 cm rod seen from above is no sheet.
    a = np.linspace(-np.pi / 2, np.pi / 2, 60)
    rod = np.stack(np.meshgrid(np.linspace(-0.05, 0.05, 40), a), axis=-1).reshape(-1, 2)
    pts = np.c_[rod[:, 0], 0.01 * np.sin(rod[:, 1]), 0.01 * np.cos(rod[:, 1])]
    top = pts[np.argmax(pts[:, 2] - np.abs(pts[:, 0]))]
    assert not sheet_edge(pts - top, UP, 0.015, 0.002)
    # Too few points in the plane say nothing, however empty the sector.
    assert not sheet_edge(face[::40] - rim, UP, 0.015, 0.002)


def _brim_on_a_crown(height: float = 0.14, n_top: int = 2500):
    """A 4 mm annular brim (r 6-11 cm) on a cylinder crown, seen from above only.

    Returns the observed cloud (brim top face and the crown's outer wall), its
    normals and brim scores, and the true brim (both faces) for hit checks.
    """
    rng = np.random.default_rng(0)
    r = np.sqrt(rng.uniform(0.06**2, 0.11**2, n_top))
    a = rng.uniform(0, 2 * np.pi, n_top)
    top = np.c_[r * np.cos(a), r * np.sin(a), np.full(n_top, height)]
    under = top - [0.0, 0.0, 0.004]
    za = rng.uniform(0.0, height - 0.004, 1500)
    wa = rng.uniform(0, 2 * np.pi, 1500)
    wall = np.c_[0.06 * np.cos(wa), 0.06 * np.sin(wa), za]
    pts = np.concatenate([top, wall])
    normals = np.concatenate([np.tile(UP, (n_top, 1)), np.c_[np.cos(wa), np.sin(wa), 0 * wa]])
    scores = np.r_[np.ones(n_top), np.zeros(1500)]
    return pts, normals, scores, np.concatenate([top, under])


def _hand_hits(pose, pts) -> int:
    """True points inside the finger or palm boxes (written apart from the planner)."""
    loc = (pts - pose.position) @ pose.rotation
    x, y, z = loc.T
    in_z = (z >= SPEC.palm_face_z) & (z <= SPEC.fingertip_z)
    finger = (np.abs(x) <= SPEC.finger_width / 2) & in_z
    finger &= (np.abs(y) >= pose.width / 2) & (np.abs(y) <= pose.width / 2 + SPEC.finger_thickness)
    px, py, pz = SPEC.palm_size
    palm = (np.abs(x) <= px / 2) & (np.abs(y) <= py / 2)
    palm &= (z <= SPEC.palm_face_z) & (z >= SPEC.palm_face_z - pz)
    return int((finger | palm).sum())


def test_a_brim_seen_from_above_is_pinched_at_its_edge() -> None:
    pts, normals, scores, brim = _brim_on_a_crown()
    view = np.array([[0.5, 0.0, 0.6], [-0.3, 0.4, 0.6]])
    grasps = plan_grasps(
        pts, scores, rng=np.random.default_rng(0), normals=normals, viewpoints=view
    )
    assert grasps and grasps[0].virtual
    g = grasps[0]
    seed = g.contact_points[0]
    assert np.hypot(*seed[:2]) > 0.10  # at the free (outer) edge, where a finger gets under
    assert abs(g.pose.rotation[2, 1]) > 0.99  # closes square across the level sheet
    assert _hand_hits(g.pose, brim) == 0  # neither face of the true brim inside the hand
    off = GraspPlannerConfig(sheet_pairs=False)
    assert (
        plan_grasps(
            pts, scores, rng=np.random.default_rng(0), normals=normals, viewpoints=view, config=off
        )
        == []
    )


def test_a_sparse_brim_widens_the_edge_test() -> None:
    # 100 points on the brim, about 9 mm apart (a bag's strap in a 4096-point
    # view gets 6 mm): a 1.5 cm disc holds too few to find the edge; five spacings do.
    pts, normals, scores, _ = _brim_on_a_crown(n_top=100)
    view = np.array([0.5, 0.0, 0.6])
    grasps = plan_grasps(
        pts, scores, rng=np.random.default_rng(0), normals=normals, viewpoints=view
    )
    assert grasps and grasps[0].virtual
    fixed = GraspPlannerConfig(sheet_spacings=0.0)
    assert (
        plan_grasps(
            pts,
            scores,
            rng=np.random.default_rng(0),
            normals=normals,
            viewpoints=view,
            config=fixed,
        )
        == []
    )


def test_a_low_brim_is_pinched_tilted_only_where_no_square_pinch_is_predicted_pure() -> None:
    # The palm is 20 cm across the closing axis: closing square to a level brim
    # 6 cm up drives it into the table, so only tilted chords are left; 14 cm
    # up the square pinch fits, is predicted to touch the brim alone, and the
    # tilted chords are not ranked at all.
    view = np.array([0.5, 0.0, 0.6])
    rng = np.random.default_rng(0)
    pts, normals, scores, _ = _brim_on_a_crown(height=0.06)
    low = plan_grasps(pts, scores, rng=rng, normals=normals, viewpoints=view)
    assert low and all(abs(g.pose.rotation[2, 1]) < 0.95 for g in low)
    pts, normals, scores, _ = _brim_on_a_crown(height=0.14)
    high = plan_grasps(pts, scores, rng=rng, normals=normals, viewpoints=view)
    assert high and all(abs(g.pose.rotation[2, 1]) > 0.99 for g in high)


def _part_heights(scene: Scene) -> dict[str, float]:
    s = scene.obj.sample_points(2000, np.random.default_rng(0))
    z = scene.to_world(s.xyz)[:, 2]
    return {p.name: float(z[s.part_ids == i].mean()) for i, p in enumerate(scene.obj.parts)}


def test_hats_rest_on_their_crown_unless_told_otherwise() -> None:
    obj = make_object("Hat", 4)  # a fedora
    down = Scene(obj)
    down.place_object(np.zeros(3), 0.3)
    _, rot = down.object_pose()
    assert rot[2, 2] < -0.95  # the object's up axis points down
    h = _part_heights(down)
    assert h["brim"] > h["crown"] + 0.02
    lowest = down.to_world(obj.mesh.vertices)[:, 2].min()
    assert abs(lowest - down.table_top) < 0.005  # resting on the table, not dropped onto it
    up = Scene(obj, SceneConfig(upside_down=()))
    up.place_object(np.zeros(3), 0.3)
    h = _part_heights(up)
    assert h["brim"] < h["crown"]
    mug = Scene(make_object("Mug", 0))  # other categories stand as built
    mug.place_object(np.zeros(3), 0.3)
    assert mug.object_pose()[1][2, 2] > 0.99


def test_upside_down_names_categories() -> None:
    with pytest.raises(TypeError, match=r"\('Hat',\)"):
        SceneConfig(upside_down="Hat")
    with pytest.raises(ValueError, match="Hatt"):
        SceneConfig(upside_down=("Hatt",))


def test_grasps_keep_their_contacts_away_from_the_regions_border() -> None:
    # A 4 mm wall whose top 2 cm band is outside the region (a rim band over a
    # bowl's wall): the border term scores each contact's distance to the
    # nearest point outside the region and moves the pinch away from the band.
    wall = trimesh.creation.box(extents=(0.10, 0.004, 0.08))
    wall.apply_translation([0.0, 0.0, 0.04])
    pts, face = trimesh.sample.sample_surface(wall, 6000, seed=0)
    pts, normals = np.asarray(pts), wall.face_normals[face]
    scores = (pts[:, 2] < 0.06).astype(float)
    outside = pts[scores < 0.5]
    drops = {}
    for w in (0.0, 1.0):
        cfg = GraspPlannerConfig(w_border=w)
        grasps = plan_grasps(pts, scores, rng=np.random.default_rng(0), normals=normals, config=cfg)
        drops[w] = np.mean([0.06 - g.contact_points[:, 2].max() for g in grasps[:3]])
        for g in grasps if w else ():  # (not computed when weighed 0)
            gap = np.linalg.norm(g.contact_points[:, None] - outside[None], axis=2).min()
            assert g.terms["border"] == pytest.approx(min(gap / cfg.border_scale, 1.0), abs=1e-6)
    assert drops[1.0] > drops[0.0], drops
