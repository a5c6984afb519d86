"""Region grasp and touch planners on observed clouds (fast, procedural fixtures)."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
import trimesh

from affsim.objects import make_object
from affsim.pointcloud import hidden_point_removal
from affsim.sim.grasp_pose import GripperSpec
from affsim.sim.normals import estimate_normals, round_part_radius
from affsim.sim.planner import (
    GraspPlannerConfig,
    TouchPlannerConfig,
    grasp_region_hit,
    plan_grasps,
    plan_touch,
)

SPEC = GripperSpec()
VIEW = np.array([0.5, 0.0, 0.3])  # looks at the mug's handle side


@pytest.fixture(scope="module")
def mug():
    obj = make_object("Mug", 0)
    full = obj.sample_points(3000, np.random.default_rng(0))
    dense = obj.sample_points(8000, np.random.default_rng(1))
    return full, dense


@pytest.fixture(scope="module")
def knife():
    return make_object("Knife", 0).sample_points(3000, np.random.default_rng(0))


def _box_cloud(extents, n=3000, seed=0):
    box = trimesh.creation.box(extents=extents)
    box.apply_translation([0.0, 0.0, extents[2] / 2])  # rests on the table z = 0
    pts, face = trimesh.sample.sample_surface(box, n, seed=seed)
    return np.asarray(pts), np.asarray(box.face_normals[face])


def _hand_hits(pose, pts, spec=SPEC):
    """Points inside the finger or palm boxes, written independently of the planner."""
    loc = (pts - pose.position) @ pose.rotation
    x, y, z = loc.T
    in_z = (z >= spec.palm_face_z) & (z <= spec.fingertip_z)
    finger = (
        (np.abs(x) <= spec.finger_width / 2)
        & (np.abs(y) >= pose.width / 2)
        & (np.abs(y) <= pose.width / 2 + spec.finger_thickness)
        & in_z
    )
    px, py, pz = spec.palm_size
    palm = (np.abs(x) <= px / 2) & (np.abs(y) <= py / 2)
    palm &= (z <= spec.palm_face_z) & (z >= spec.palm_face_z - pz)
    return int((finger | palm).sum())


def _hand_corners_z(pose, spec=SPEC):
    """World z of the fingertips' and the palm's corners."""
    hw = pose.width / 2 + spec.finger_thickness
    fx = spec.finger_width / 2
    px, py, pz = spec.palm_size
    tips = [[sx * fx, sy * hw, spec.fingertip_z] for sx in (-1, 1) for sy in (-1, 1)]
    palm = [
        [sx * px / 2, sy * py / 2, spec.palm_face_z - d]
        for sx in (-1, 1)
        for sy in (-1, 1)
        for d in (0.0, pz)
    ]
    return (pose.position + np.asarray(tips + palm) @ pose.rotation.T)[:, 2]


def test_mug_full_cloud_grasps_the_handle(mug) -> None:
    full, _ = mug
    mask = full.mask("grasp").astype(np.float32)
    grasps = plan_grasps(full.xyz, mask, rng=np.random.default_rng(0))
    assert 0 < len(grasps) <= GraspPlannerConfig().k
    assert all(a.quality >= b.quality for a, b in itertools.pairwise(grasps))
    best = grasps[0]
    assert grasp_region_hit(best.contact_points, full.xyz, mask) == 1.0
    assert _hand_hits(best.pose, full.xyz) == 0
    assert not best.region_fallback
    assert best.pose.width <= SPEC.max_opening
    np.testing.assert_allclose(best.contact_points, full.xyz[list(best.contact_indices)])
    # The closing axis runs through both contacts, perpendicular to the approach.
    axis = np.diff(best.contact_points, axis=0)[0]
    assert abs(axis @ best.pose.closing_axis) / np.linalg.norm(axis) > 0.99
    assert abs(best.pose.approach @ best.pose.closing_axis) < 1e-9


def test_mug_partial_view_grasps_the_handle(mug) -> None:
    _, dense = mug
    vis = hidden_point_removal(dense.xyz, VIEW)
    noise = np.random.default_rng(2).normal(0.0, 2e-4, (len(vis), 3))
    pts = dense.xyz[vis] + noise
    mask = dense.mask("grasp")[vis].astype(np.float32)
    assert len(vis) < 0.5 * len(dense.xyz)
    grasps = plan_grasps(pts, mask, rng=np.random.default_rng(0), viewpoints=VIEW)
    assert grasps
    best = grasps[0]
    assert grasp_region_hit(best.contact_points, dense.xyz, dense.mask("grasp")) == 1.0
    assert _hand_hits(best.pose, pts) == 0


def test_box_grasp_is_antipodal_and_fits() -> None:
    pts, normals = _box_cloud((0.04, 0.06, 0.1))
    grasps = plan_grasps(pts, np.ones(len(pts)), rng=np.random.default_rng(0), normals=normals)
    assert grasps
    for g in grasps:
        assert not g.virtual  # both faces are observed
        i, j = g.contact_indices
        assert normals[i] @ normals[j] < -0.99  # opposite faces
        assert abs(normals[i] @ g.pose.closing_axis) > 0.9
        assert g.pose.width <= SPEC.max_opening
        assert g.terms["antipodal"] > 0.5
        assert _hand_hits(g.pose, pts) == 0
    # Without given normals the estimated ones must do as well.
    est = plan_grasps(pts, np.ones(len(pts)), rng=np.random.default_rng(0))
    assert est and normals[est[0].contact_indices[0]] @ normals[est[0].contact_indices[1]] < -0.95


def _one_sided_rod(radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(every surface point, the points a camera at the returned viewpoint sees, viewpoint)."""
    rod = trimesh.creation.cylinder(radius=radius, height=0.12, sections=64)
    rod.apply_translation([0.0, 0.0, 0.06])
    pts, face = trimesh.sample.sample_surface(rod, 4000, seed=0)
    pts, normals = np.asarray(pts), rod.face_normals[face]
    view = np.array([0.4, 0.0, 0.46])
    ray = (view - pts) / np.linalg.norm(view - pts, axis=1, keepdims=True)
    front = np.einsum("ij,ij->i", normals, ray) > 0.3  # the far half is never seen
    seen = pts[front] + np.random.default_rng(0).normal(0.0, 3e-4, (int(front.sum()), 3))
    return pts, seen, view


def test_one_sided_view_of_a_rod_gets_a_virtual_grasp() -> None:
    radius = 0.012
    pts, seen, view = _one_sided_rod(radius)
    ones = np.ones(len(seen))
    grasps = plan_grasps(seen, ones, rng=np.random.default_rng(0), viewpoints=view)
    assert grasps and grasps[0].virtual and grasps[0].contact_indices[1] == -1
    assert grasps[0].pose.width >= 2 * radius + 0.01
    assert _hand_hits(grasps[0].pose, pts) == 0  # not even the unseen far side
    off = GraspPlannerConfig(virtual_pairs=False)
    assert plan_grasps(seen, ones, rng=np.random.default_rng(0), viewpoints=view, config=off) == []


def test_guessed_round_pairs_stay_narrower_than_observed_ones() -> None:
    """The 10 cm hand pinches an 8.5 cm box seen on both faces, but guesses no
    8 cm round part from one side (max_virtual_width: on hats such guesses
    were a brim's join to the crown)."""
    assert SPEC.max_opening >= 0.1
    pts, normals = _box_cloud((0.085, 0.12, 0.1))
    wide = plan_grasps(pts, np.ones(len(pts)), rng=np.random.default_rng(0), normals=normals)
    assert wide and min(g.pose.width for g in wide) > 0.085
    _, seen, view = _one_sided_rod(0.04)
    ones = np.ones(len(seen))

    def guessed_widths(config: GraspPlannerConfig) -> list[float]:
        grasps = plan_grasps(seen, ones, rng=np.random.default_rng(0), viewpoints=view, config=config)
        assert grasps and all(g.virtual for g in grasps)  # the rod's far side is never seen
        return [float(np.linalg.norm(np.subtract(*g.contact_points))) for g in grasps]

    assert max(guessed_widths(GraspPlannerConfig())) <= GraspPlannerConfig().max_virtual_width + 1e-9
    assert max(guessed_widths(GraspPlannerConfig(max_virtual_width=0.095))) > 0.075


def test_too_wide_object_yields_no_candidates() -> None:
    pts, normals = _box_cloud((0.2, 0.2, 0.2))
    assert plan_grasps(pts, np.ones(len(pts)), rng=np.random.default_rng(0)) == []
    assert plan_grasps(pts, np.ones(len(pts)), rng=np.random.default_rng(0), normals=normals) == []


@pytest.mark.parametrize("table_z", [0.0, 0.7])
def test_hand_stays_above_the_table(mug, knife, table_z) -> None:
    full, _ = mug
    clearance = GraspPlannerConfig().table_clearance
    shift = np.array([0.0, 0.0, table_z])
    for sample, aff in ((full, "grasp"), (knife, "grasp")):
        grasps = plan_grasps(
            sample.xyz + shift,
            sample.mask(aff).astype(float),
            rng=np.random.default_rng(0),
            table_z=table_z,
        )
        assert grasps, aff
        for g in grasps:
            assert _hand_corners_z(g.pose).min() >= table_z + clearance - 1e-9


def test_same_rng_same_grasps(mug) -> None:
    full, _ = mug
    mask = full.mask("grasp").astype(np.float32)
    a = plan_grasps(full.xyz, mask, rng=np.random.default_rng(7))
    b = plan_grasps(full.xyz, mask, rng=np.random.default_rng(7))
    assert len(a) == len(b) > 0
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.pose.matrix(), y.pose.matrix())
        assert x.pose.width == y.pose.width and x.contact_indices == y.contact_indices


def test_weak_scores_fall_back_to_the_top_points(mug) -> None:
    full, _ = mug
    scores = 0.4 * full.mask("grasp") + 0.05  # nothing reaches the threshold
    grasps = plan_grasps(full.xyz, scores, rng=np.random.default_rng(0))
    assert grasps and grasps[0].region_fallback
    assert grasp_region_hit(grasps[0].contact_points, full.xyz, full.mask("grasp")) == 1.0


def test_grasp_region_hit_counts_contacts() -> None:
    pts = np.array([[0.0, 0, 0], [0.1, 0, 0], [0.2, 0, 0]])
    mask = np.array([1.0, 0.0, 1.0])
    assert grasp_region_hit(pts[[0, 2]], pts, mask) == 1.0
    assert grasp_region_hit(pts[[0, 1]], pts, mask) == 0.5
    assert grasp_region_hit(np.array([[0.0, 0.5, 0.0]]), pts, mask) == 0.0  # too far from any


@pytest.mark.parametrize("viewpoints", [None, np.array([[0.3, 0.2, 0.5], [-0.3, -0.2, 0.5]])])
def test_touch_lands_on_the_knife_blade(knife, viewpoints) -> None:
    cut = knife.mask("cut")
    t = plan_touch(
        knife.xyz, cut.astype(float), rng=np.random.default_rng(0), viewpoints=viewpoints
    )
    assert t is not None
    assert cut[t.index]
    assert np.linalg.norm(t.point - knife.xyz[t.index]) < 0.005
    assert np.linalg.norm(t.direction) == pytest.approx(1.0)
    assert t.direction @ knife.normals[t.index] < -0.9  # into the surface
    assert t.start[2] > 0.05  # from above, not through the table
    np.testing.assert_allclose(t.start, t.point - 0.1 * t.direction)


def test_touch_is_deterministic_and_checks_line_of_sight(mug) -> None:
    full, _ = mug
    scores = full.mask("contain").astype(float)  # the inside of the cup
    a = plan_touch(full.xyz, scores, rng=np.random.default_rng(3))
    b = plan_touch(full.xyz, scores, rng=np.random.default_rng(3))
    assert a is not None and b is not None
    np.testing.assert_array_equal(a.start, b.start)
    # No observed point blocks the stroke apart from the target's own surface.
    seg = a.point - a.start
    rel = full.xyz - a.start
    t = np.clip(rel @ seg / (seg @ seg), 0.0, 1.0)
    dist = np.linalg.norm(rel - t[:, None] * seg, axis=1)
    far_from_target = np.linalg.norm(full.xyz - a.point, axis=1) > 0.01
    assert dist[far_from_target].min() > SPEC.probe_radius
    assert a.start[2] > 0.0


def test_touch_gives_none_when_the_region_faces_the_table() -> None:
    pts, normals = _box_cloud((0.05, 0.05, 0.05), n=2000)
    bottom = (normals[:, 2] < -0.9).astype(float)
    assert plan_touch(pts, bottom, rng=np.random.default_rng(0)) is None
    assert plan_touch(pts, bottom, rng=np.random.default_rng(0), normals=normals) is None


def test_estimated_normals_face_out_of_a_sphere() -> None:
    rng = np.random.default_rng(0)
    d = rng.normal(size=(2000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    pts = 0.05 * d + [0.0, 0.0, 0.1]
    n = estimate_normals(pts)
    assert np.einsum("ij,ij->i", n, d).min() > 0.95
    view = np.array([0.4, 0.0, 0.3])
    vis = hidden_point_removal(pts, view)
    nv = estimate_normals(pts[vis], viewpoint=view)
    assert np.median(np.einsum("ij,ij->i", nv, d[vis])) > 0.99
    assert (np.einsum("ij,ij->i", nv, d[vis]) > 0).mean() > 0.98


def test_round_part_radius_from_one_side() -> None:
    rng = np.random.default_rng(0)
    ang = rng.uniform(-1.2, 1.2, 3000)  # the visible ~140 degrees of a rod along z
    rod = np.stack([0.015 * np.cos(ang), 0.015 * np.sin(ang), rng.uniform(-0.05, 0.05, 3000)], 1)
    seed = np.array([0.015, 0.0, 0.0])
    r = round_part_radius(rod - seed, np.array([1.0, 0, 0]), 0.003, 0.006, 0.035, 0.25)
    assert r == pytest.approx(0.015, rel=0.1)
    face = np.c_[np.zeros(2000), rng.uniform(-0.03, 0.03, (2000, 2))]  # a flat face, head-on
    assert round_part_radius(face, np.array([1.0, 0, 0]), 0.003, 0.006, 0.035, 0.25) == np.inf


@pytest.mark.parametrize("plan", [plan_grasps, plan_touch])
def test_bad_inputs_raise(plan) -> None:
    rng = np.random.default_rng(0)
    pts, _ = _box_cloud((0.04, 0.06, 0.1), n=200)
    with pytest.raises(ValueError, match="scores"):
        plan(pts, np.ones(len(pts) - 1), rng=rng)
    bad = pts.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        plan(bad, np.ones(len(pts)), rng=rng)
    with pytest.raises(ValueError, match="empty"):
        plan(np.zeros((0, 3)), np.zeros(0), rng=rng)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        plan(pts, np.full(len(pts), 2.0), rng=rng)
    with pytest.raises(ValueError, match="normals"):
        plan(pts, np.ones(len(pts)), rng=rng, normals=np.ones((3, 3)))
    with pytest.raises(TypeError, match="Generator"):
        plan(pts, np.ones(len(pts)), rng=0)


def test_configs_quote_the_bad_value() -> None:
    with pytest.raises(ValueError, match=r"1\.5"):
        GraspPlannerConfig(threshold=1.5)
    with pytest.raises(ValueError, match="95"):
        GraspPlannerConfig(friction_deg=95)
    with pytest.raises(ValueError, match="weights"):
        GraspPlannerConfig(w_region=-1.0)
    assert hash(GraspPlannerConfig()) == hash(GraspPlannerConfig())  # usable as a key
    with pytest.raises(ValueError, match="-1"):
        TouchPlannerConfig(los_margin=-1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        GraspPlannerConfig().k = 3  # type: ignore[misc]


def test_config_margins_and_pad_thickness_are_checked() -> None:
    with pytest.raises(ValueError, match="virtual_margin"):
        GraspPlannerConfig(virtual_margin=-0.01)
    with pytest.raises(ValueError, match=r"pad_margin=-0\.001"):
        GraspPlannerConfig(pad_margin=-0.001)
    with pytest.raises(ValueError, match="pad_thickness"):
        GripperSpec(pad_thickness=0.02)


@pytest.mark.parametrize(("rim_y", "rim_touched"), [(0.0125, False), (0.016, True)])
def test_pads_set_back_the_finger_above_them(rim_y: float, rim_touched: bool) -> None:
    # A region wall at the pads (|y| = 1 cm) under a non-region rim behind the
    # pads: the finger above the pads is set back 4 mm, so a rim 2.5 mm proud
    # is not touched first and one 6 mm proud is.
    from affsim.sim.hand_geometry import pad_scores

    z_pad = np.linspace(-0.009, 0.009, 7)
    wall = np.array([[0.0, sy * 0.01, z] for sy in (1.0, -1.0) for z in z_pad])
    rim = np.array([[0.0, rim_y, -0.02], [0.0, rim_y, -0.025]])
    pts = np.concatenate([wall, rim])
    scores = np.r_[np.ones(len(wall)), np.zeros(len(rim))]
    tcp, rot, width = np.zeros((1, 3)), np.eye(3)[None], np.array([0.04])
    pads, off = pad_scores(pts, scores, tcp, rot, width, SPEC, 0.001)  # contacts within 1 mm
    assert pads[0, 1] == 1.0  # the -y side has no rim
    assert (pads[0, 0] < 1.0) == rim_touched == off[0, 0], (pads, off)
    assert not off[0, 1]


def test_grasps_predicted_to_touch_only_the_region_come_first(mug) -> None:
    # Wall pinches of the mug's body often also touch its rim (not
    # wrap_grasp); one such contact fails a grasp, so whatever their quality
    # they must rank after every grasp whose fingers touch body points only.
    full, _ = mug
    mask = full.mask("wrap_grasp").astype(np.float32)
    many = GraspPlannerConfig(k=128, nms_distance=0.0)
    grasps = plan_grasps(full.xyz, mask, rng=np.random.default_rng(0), config=many)
    pure = [g.terms["region"] == 1.0 for g in grasps]
    assert any(pure) and not all(pure), pure  # both kinds are on offer
    assert pure == sorted(pure, reverse=True), pure
    assert [g.predicted_pure for g in grasps] == pure  # the flag says so (0/1 scores)
    by_quality = [g.terms["region"] == 1.0 for g in sorted(grasps, key=lambda g: -g.quality)]
    assert by_quality != sorted(by_quality, reverse=True)  # quality alone would mix them


def test_guessed_pairs_next_to_the_region_border_are_not_predicted_pure() -> None:
    """A guessed far side is a guess: within virtual_border x border_scale of a
    point outside the region that no pad touches (a hat's crown under its brim),
    a guessed pair is not ranked as touching the region alone."""
    _, seen, view = _one_sided_rod(0.012)
    radial = seen[:, :2] / np.linalg.norm(seen[:, :2], axis=1, keepdims=True)
    band = (seen[:, 2] > 0.03) & (seen[:, 2] < 0.09) & (np.linalg.norm(seen[:, :2], axis=1) > 0.011)
    inner = seen[band].copy()  # outside points 4 mm inside the seen surface
    inner[:, :2] -= 0.004 * radial[band]
    pts = np.concatenate([seen, inner])
    scores = np.r_[np.ones(len(seen)), np.zeros(len(inner))]

    def pure_near(virtual_border: float) -> list[bool]:
        config = GraspPlannerConfig(k=32, virtual_border=virtual_border)
        grasps = plan_grasps(pts, scores, rng=np.random.default_rng(0), viewpoints=view, config=config)
        near = [g for g in grasps if g.virtual and np.min(np.linalg.norm(inner - pts[g.contact_indices[0]], axis=1)) < 0.006]
        assert near
        return [g.predicted_pure for g in near]

    assert not any(pure_near(GraspPlannerConfig().virtual_border))
    assert any(pure_near(0.0))
