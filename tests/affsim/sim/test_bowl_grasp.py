"""Grasps of a bowl's wall below its rim band: the pads' margin toward the
palm, TCPs pushed deeper than the contacts, and a pinned oracle episode."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.benchmarks.oracle import Episode, _setup, run_episode
from affsim.sim.grasp_pose import GripperSpec
from affsim.sim.hand_geometry import pad_scores
from affsim.sim.planner import GraspPlannerConfig, plan_grasps

SPEC = GripperSpec()


@pytest.mark.parametrize(("margin", "rim_touched"), [(0.0, False), (0.005, True)])
def test_the_pad_margin_counts_what_lies_just_past_the_pads(margin, rim_touched) -> None:
    # A region wall at the pads (|y| = 1 cm) and a non-region rim level with it
    # 3 mm past the pads' base toward the palm: behind the pads the finger is
    # set back, so the rim is not a contact, unless the pads are taken to
    # reach 5 mm farther (a coarse convex piece of the rim band touched by the
    # pad's corner: the bowl misses traced on 2026-12-25).
    z_pad = np.linspace(-0.009, 0.009, 7)
    wall = np.array([[0.0, sy * 0.01, z] for sy in (1.0, -1.0) for z in z_pad])
    rim = np.array([[0.0, 0.01, SPEC.pad_base_z - 0.003]])
    pts = np.concatenate([wall, rim])
    scores = np.r_[np.ones(len(wall)), np.zeros(len(rim))]
    tcp, rot, width = np.zeros((1, 3)), np.eye(3)[None], np.array([0.04])
    pads, off = pad_scores(pts, scores, tcp, rot, width, SPEC, 0.001, margin=margin)
    assert bool(off[0, 0]) == rim_touched == bool(pads[0, 0] < 1.0), (pads, off)
    assert not off[0, 1]
    # a per-pose margin: one pose with, one without
    two = pad_scores(
        pts,
        scores,
        np.zeros((2, 3)),
        np.repeat(rot, 2, 0),
        np.repeat(width, 2),
        SPEC,
        0.001,
        margin=np.array([0.005, 0.0]),
    )[1]
    assert two[:, 0].tolist() == [True, False]


def _tcp_shift(g) -> float:
    """How far the TCP lies past the contacts' midpoint along the approach (m)."""
    return float((g.pose.position - g.contact_points.mean(axis=0)) @ g.pose.rotation[:, 2])


def test_observed_pairs_get_deeper_tcps_and_sheets_do_not() -> None:
    # A thin upright wall (a bowl's, seen from both sides): the pads may sit
    # below the contacts (a positive shift), keeping them off what is above.
    z = np.arange(0.02, 0.08, 0.003)
    x = np.arange(-0.03, 0.031, 0.003)
    xx, zz = np.meshgrid(x, z)
    face = np.c_[xx.ravel(), np.zeros(xx.size), zz.ravel()]
    half = np.array([0.0, 0.002, 0.0])  # a 4 mm wall
    pts = np.concatenate([face + half, face - half])
    normals = np.concatenate(
        [np.tile([0, 1.0, 0], (len(face), 1)), np.tile([0, -1.0, 0], (len(face), 1))]
    )
    scores = np.ones(len(pts), np.float32)
    many = GraspPlannerConfig(k=64, nms_distance=0.0, nms_angle_deg=0.0)
    grasps = plan_grasps(pts, scores, rng=np.random.default_rng(0), normals=normals, config=many)
    shifts = {round(_tcp_shift(g), 4) for g in grasps if not g.virtual}
    assert max(shifts) > 0.005, shifts
    # a brim seen from above gets guessed sheet pairs: never pushed past its edge
    g = np.arange(-0.12, 0.1201, 0.004)
    xy = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    xy = xy[(np.linalg.norm(xy, axis=1) <= 0.12) & (np.linalg.norm(xy, axis=1) >= 0.07)]
    brim = np.c_[xy, np.full(len(xy), 0.09)]
    sheet = plan_grasps(
        brim,
        np.ones(len(brim), np.float32),
        rng=np.random.default_rng(0),
        normals=np.tile([0, 0, 1.0], (len(brim), 1)),
        viewpoints=np.array([[0.5, 0.0, 0.6]]),
        config=many,
    )
    assert sheet and all(g.virtual for g in sheet)
    assert max(_tcp_shift(g) for g in sheet) <= 1e-9


def test_a_bowl_wall_is_held_below_its_rim_band() -> None:
    # Oracle Bowl wrap_grasp seed 38 (a conical bowl): before the pad margin
    # and the deeper TCPs, a pinch 18 mm under the top had its pads' upper
    # corner on the rim band (pour) and failed; now it is held on the body alone.
    rec = run_episode(Episode("grasp", "Bowl", "wrap_grasp", 38))
    assert rec["success"] and rec["in_region"] == 1.0, rec


def test_a_wall_seen_from_inside_only_gets_a_guessed_partner() -> None:
    # Oracle Bowl wrap_grasp seed 16 (a footed hemispherical bowl): below the
    # rim band the view shows the wall's inside but not its outside, so none of
    # 400 seeds had an observed partner and the episode went unplanned.  A wall
    # 5 mm thick guessed behind the inside face gives a pinch below the band.
    _, rng, scores, cloud, _ = _setup(Episode("grasp", "Bowl", "wrap_grasp", 16))
    state = rng.bit_generator.state
    view = cloud.camera_positions
    grasps = plan_grasps(cloud.points, scores, rng=rng, viewpoints=view)
    assert grasps and grasps[0].virtual
    rng.bit_generator.state = state
    no_walls = GraspPlannerConfig(wall_pairs=False)
    assert plan_grasps(cloud.points, scores, rng=rng, viewpoints=view, config=no_walls) == []
    rec = run_episode(Episode("grasp", "Bowl", "wrap_grasp", 16))
    assert rec["success"] and rec["in_region"] == 1.0, rec
