"""Region grasp and touch planners on an observed point cloud (pure numpy).

Both planners read only what a policy can see: an observed cloud (partial,
noisy, world frame, the table top is the plane ``z = table_z``) and per-point
region scores in [0, 1] from ground truth or a model.  The oracle and every
model share them, so differences in task success come from the segmentation
alone.  Given the same ``rng`` state they return the same plan.

Grasps close on antipodal pairs of observed points.  Where a one-sided view
shows no partner behind a region point, a *virtual* partner is guessed from
the visible silhouette of a round part (a handle, a neck); those rank below
observed pairs and carry the index -1.  A grasp's region score is that of
what its fingers will touch first when closing (a bottle's lip above the
neck it aims at, a mug's rim above its wall), not just of the two seeds:
success needs every finger contact inside the region.  Collisions are
checked against observed points only; unseen geometry can still be hit.

The contact pairs (observed, and the guessed partners of round parts and of
sheets seen at their free edge) come from :mod:`affsim.sim.contact_pairs`.
The touch planner lives in :mod:`affsim.sim.touch` and is re-exported here;
the hand's box geometry and its collision, clearance and finger-contact
tests live in :mod:`affsim.sim.hand_geometry`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from affsim.checks import check_cloud
from affsim.sim.contact_pairs import GUESSED_WALL, TILTED_SHEET, antipodal_pairs
from affsim.sim.grasp_pose import GraspPose, GripperSpec
from affsim.sim.hand_geometry import (
    box_corners,
    clearance,
    collide,
    hand_boxes,
    hand_frame,
    pad_scores,
)
from affsim.sim.normals import (
    check_planner_scores,
    check_positive,
    prepare_cloud,
    select_region,
)
from affsim.sim.touch import TouchCandidate, TouchPlannerConfig, plan_touch

__all__ = [
    "GRASP_TERMS",
    "GraspCandidate",
    "GraspPlannerConfig",
    "TouchCandidate",
    "TouchPlannerConfig",
    "grasp_region_hit",
    "plan_grasps",
    "plan_touch",
]

GRASP_TERMS = ("region", "antipodal", "above", "centroid", "clearance", "border")


@dataclass(frozen=True)
class GraspPlannerConfig:
    """Parameters of :func:`plan_grasps` (lengths in metres)."""

    threshold: float = 0.5  # a point is in the region when its score is >= this
    min_region_points: int = 5  # fewer region points than this: fall back to the top scores
    fallback_fraction: float = 0.05  # share of the cloud taken as the fallback region
    n_samples: int = 400  # region points tried as the first contact
    friction_deg: float = 25.0  # friction-cone half angle both contacts must satisfy
    line_radius: float = 0.003  # second contact lies this close to the line along -normal
    virtual_pairs: bool = True  # guess the hidden far contact where no partner is observed
    virtual_gap: float = 0.006  # a larger jump in depth ends the visible part
    virtual_roundness: float = 0.25  # max interquartile spread / median of the fitted radii
    virtual_inflation: float = 1.2  # the guessed thickness is scaled by this for safety
    # A flat face seen near its free edge with nothing behind it (a hat's brim,
    # a cap's visor, seen from above) is taken for a sheet this thick; a 4096
    # point cloud rarely shows a 3-5 mm edge face, so the thickness is guessed.
    # The opening margin leaves the far finger room for a thicker one.
    sheet_pairs: bool = True
    sheet_thickness: float = 0.004
    sheet_radius: float = 0.015  # neighbourhood of the edge test (sheet_edge) ...
    sheet_spacings: float = 5.0  # ... at least this many times the region's point spacing
    sheet_flatness: float = 0.002  # points this close to the face's plane are on it
    sheet_tilt_deg: float = 35.0  # where no square pinch fits, sheet chords tilt this far too
    # A face with no partner, no round fit and no free edge that curves toward
    # its normal (the ring wall_radius/2..wall_radius round it lies wall_sag out,
    # in the median) is taken for a wall this thick: a bowl's wall deep below
    # its rim is seen inside, not outside.  Those pinches are ranked only where
    # nothing else is predicted to touch the region alone.
    wall_pairs: bool = True
    wall_thickness: float = 0.005
    wall_radius: float = 0.02
    wall_sag: float = 0.0003
    # Thinner pairs are noise or one surface; a mug's or bowl's 3 mm wall is not.
    min_pair_distance: float = 0.0025
    max_pair_margin: float = 0.005  # pair distance <= max_opening - this (a 9.4 cm bottle fits)
    virtual_margin: float = 0.01  # the same for a guessed (virtual) pair: its far side is unseen
    # The widest guessed (round) pair, whatever the hand opens to: with a 10 cm
    # hand, 8-9 cm circles fitted where a hat's brim joins its crown ranked
    # first and put a pad on the crown (Hat 94 -> 84% in the oracle benchmark).
    max_virtual_width: float = 0.07
    # A guessed pair is predicted pure only if its seed lies at least this
    # fraction of border_scale from the nearest observed point outside the region.
    virtual_border: float = 0.3
    opening_margin: float = 0.015  # opening = pair distance + this (clamped to max_opening)
    # Poses collision-checked at most (best first), bounds the run time; top-down
    # approaches to a bottle's body rank high and all collide, so allow many.
    max_checks: int = 8192
    n_approaches: int = 8  # evenly spaced approach directions per pair, besides the special ones
    # TCP shifts along the approach; -0.01 puts the contacts 1 mm from the fingertips,
    # which flat objects lying on the table (scissors, a knife) need; the positive
    # ones put the pads below the contacts, off what is above them (a bowl's rim
    # band over its wall).  Sheets take only the shifts back (see _rank_pairs).
    depth_offsets: tuple[float, ...] = (0.0, -0.006, -0.01, 0.006, 0.01)
    approach_distance: float = 0.10  # palm box swept back this far: the path from the pre-grasp
    collision_margin: float = 0.001  # boxes are inflated by this against sensor noise
    # Every hand corner stays this far above the table.  Scissor rings are
    # 6-9 mm tall and rounded: fingertips 3 mm up meet them above their widest
    # line, and the squeeze then pushes them out downward.
    table_clearance: float = 0.0015
    clearance_scale: float = 0.01  # clearance at which the clearance term saturates
    normal_k: int = 16  # neighbours for normal estimation when normals are not given
    k: int = 10  # candidates returned at most
    pool: int = 128  # collision-free poses (best first) ranked again on what the pads touch
    contact_depth: float = 0.003  # points this close to the outermost under a finger touch it
    # On observed pairs the predicted pads reach this much farther toward the
    # palm: a rim band's coarse convex piece, or its unsampled edge, just past
    # them is touched by the pad's corner.  (On guessed pairs it cost hats 2 of
    # 50 and gained nothing measured.)
    pad_margin: float = 0.005
    nms_distance: float = 0.01  # returned candidates differ by this TCP distance ...
    nms_angle_deg: float = 20.0  # ... or this approach angle
    # Ranking weights; each term is in [0, 1] and quality is their weighted mean.
    # Score of what the fingers touch first (the worse finger); it outweighs the
    # rest because one contact off the region fails the grasp.
    w_region: float = 4.0
    w_antipodal: float = 1.0  # 1: normals along the closing axis, 0: at the cone's edge
    w_above: float = 0.5  # 1: straight down, 0.5: horizontal, 0: from below
    w_centroid: float = 0.5  # TCP near the region's centroid
    w_clearance: float = 0.5  # free space around the hand, saturating at clearance_scale
    # Contacts far from the region's border (the nearest point outside it),
    # saturating at border_scale: a neck held next to the lip, a wall next to
    # a rim band, is one slip, or one coarse convex piece, from touching it.
    w_border: float = 1.0
    border_scale: float = 0.02

    @property
    def weights(self) -> dict[str, float]:
        """The ranking weights by term name (see ``GRASP_TERMS``)."""
        return {t: getattr(self, f"w_{t}") for t in GRASP_TERMS}

    def __post_init__(self) -> None:
        if not 0.0 < self.threshold <= 1.0:
            raise ValueError(f"threshold must be in (0, 1], got {self.threshold!r}")
        if not 0.0 < self.fallback_fraction <= 1.0:
            raise ValueError(f"fallback_fraction must be in (0, 1], got {self.fallback_fraction!r}")
        if not 0.0 < self.friction_deg < 90.0:
            raise ValueError(f"friction_deg must be in (0, 90), got {self.friction_deg!r}")
        check_positive(self, "min_region_points", "n_samples", "line_radius", "min_pair_distance")
        check_positive(self, "max_checks", "n_approaches", "clearance_scale", "normal_k", "k")
        check_positive(self, "pool", "contact_depth", "sheet_thickness", "sheet_radius")
        check_positive(self, "sheet_flatness", "border_scale", "wall_thickness", "wall_radius")
        check_positive(self, "wall_sag", "max_virtual_width")
        if self.sheet_spacings < 0:
            raise ValueError(
                f"sheet_spacings must be >= 0 (0: a fixed radius), got {self.sheet_spacings!r}"
            )
        if (
            min(
                self.max_pair_margin,
                self.virtual_margin,
                self.opening_margin,
                self.approach_distance,
                self.pad_margin,
            )
            < 0
        ):
            raise ValueError(
                f"margins must be >= 0, got max_pair_margin={self.max_pair_margin!r}, virtual_margin={self.virtual_margin!r}, opening_margin={self.opening_margin!r}, approach_distance={self.approach_distance!r}, pad_margin={self.pad_margin!r}"
            )
        if not self.depth_offsets:
            raise ValueError(f"depth_offsets must not be empty, got {self.depth_offsets!r}")
        if min(self.weights.values()) < 0 or sum(self.weights.values()) <= 0:
            raise ValueError(f"ranking weights must be >= 0 and not all 0, got {self.weights!r}")


@dataclass(frozen=True, eq=False)
class GraspCandidate:
    """One planned grasp.

    Attributes:
        pose: hand pose and opening, world frame.
        quality: weighted mean of the ranking terms, in [0, 1].
        contact_indices: indices into the cloud of the two contacts; the
            second is -1 for a virtual contact (guessed behind a one-sided view).
        contact_points: (2, 3) the contact positions.
        terms: each ranking term in [0, 1] (see ``GRASP_TERMS``).
        region_fallback: True when the thresholded region had fewer than
            ``min_region_points`` points and the top-scoring points stood in.
        predicted_pure: True when both fingers are predicted to touch region
            points only (such candidates rank first).
    """

    pose: GraspPose
    quality: float
    contact_indices: tuple[int, int]
    contact_points: np.ndarray
    terms: dict[str, float]
    region_fallback: bool = False
    predicted_pure: bool = False

    @property
    def virtual(self) -> bool:
        """True when the second contact was guessed, not observed."""
        return self.contact_indices[1] < 0


def _approaches(axis, centre, cloud_centre, vps, n_even, rng):
    """Approach directions perpendicular to each closing axis.

    Evenly spaced ones at a random phase, plus the ones closest to straight
    down, to the view direction(s) and to "from outside toward the cloud's
    centre", where those are not parallel to the axis.

    Args:
        axis: (M, 3) unit closing axes.
        centre: (M, 3) contact midpoints.

    Returns:
        (M, A, 3) unit approaches and (M, A) bool, False where undefined.
    """
    ref = np.where(np.abs(axis[:, 2:]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    u = np.cross(axis, ref)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(axis, u)
    ang = rng.uniform(0.0, 2 * np.pi / n_even, size=(len(axis), 1))
    ang = ang + 2 * np.pi * np.arange(n_even) / n_even
    even = np.cos(ang)[..., None] * u[:, None] + np.sin(ang)[..., None] * v[:, None]
    wanted = [np.broadcast_to([0.0, 0.0, -1.0], centre.shape), cloud_centre - centre]
    wanted += [] if vps is None else [centre - vp for vp in vps]
    w = np.stack(wanted, axis=1)  # (M, W, 3)
    w = w - np.einsum("mwj,mj->mw", w, axis)[..., None] * axis[:, None]
    length = np.linalg.norm(w, axis=2, keepdims=True)
    w = w / np.maximum(length, 1e-12)
    dirs = np.concatenate([even, w], axis=1)
    ok = np.concatenate([np.ones(even.shape[:2], bool), length[..., 0] > 1e-6], axis=1)
    return dirs, ok


def plan_grasps(
    points: np.ndarray,
    scores: np.ndarray,
    *,
    spec: GripperSpec = GripperSpec(),
    table_z: float = 0.0,
    rng: np.random.Generator,
    config: GraspPlannerConfig = GraspPlannerConfig(),
    normals: np.ndarray | None = None,
    viewpoints: np.ndarray | None = None,
) -> list[GraspCandidate]:
    """Antipodal parallel-jaw grasps on the scored region of an observed cloud.

    Args:
        points: (N, 3) observed points, world frame.
        scores: (N,) region scores in [0, 1].
        spec: gripper geometry.
        table_z: height of the table top; no hand corner may go below
            ``table_z + config.table_clearance``.
        rng: source of the sampled contacts and approach phases.
        config: planner parameters.
        normals: (N, 3) outward normals, or ``None`` to estimate them.
        viewpoints: (3,) or (V, 3) camera positions (orient normals, add the
            view direction to the approaches), or ``None``.

    Returns:
        At most ``config.k`` collision-free candidates, best first (those whose
        fingers are predicted to touch only region points before the rest); empty when
        no antipodal pair fits the gripper.
    """
    p, s, n, vps = prepare_cloud(points, scores, rng, normals, viewpoints, config.normal_k)
    region, fallback = select_region(
        s, config.threshold, config.min_region_points, config.fallback_fraction
    )
    in_region = np.zeros(len(p), dtype=bool)
    in_region[region] = True
    seeds = np.sort(rng.choice(region, size=min(config.n_samples, len(region)), replace=False))
    max_distance = spec.max_opening - config.max_pair_margin
    *pairs, kind = antipodal_pairs(p, n, seeds, in_region, config, max_distance)

    def rank(sel):
        picked = tuple(a[sel] for a in (*pairs, kind))
        return _rank_pairs(p, s, n, vps, region, fallback, spec, table_z, rng, config, picked)

    # Tilted pinches of a sheet, then guessed walls, are ranked only where
    # nothing before them is predicted to touch the region alone (so the pairs
    # before them, and their approach draws, stay as they are), and are taken
    # where they are predicted pure or nothing else fits.
    first = kind < TILTED_SHEET
    cands: list[GraspCandidate] = rank(first) if first.any() else []
    for later in (kind == TILTED_SHEET, kind == GUESSED_WALL):
        if later.any() and not (cands and cands[0].predicted_pure):
            guessed = rank(later)
            if guessed and (guessed[0].predicted_pure or not cands):
                cands = guessed
    return cands


def _border_term(p, s, pi, qi, pair, config) -> np.ndarray:
    """(K,) the pooled poses' contacts' distance to the nearest point outside
    the region, over ``config.border_scale``, clipped to [0, 1] (the worse
    contact; a guessed one does not count)."""
    outside = p[s < config.threshold]
    if len(outside) == 0 or config.w_border == 0:
        return np.ones(len(pair))
    tree = cKDTree(outside)
    near = tree.query(p[pi[pair]])[0]
    far = np.where(qi[pair] >= 0, tree.query(p[np.maximum(qi[pair], 0)])[0], np.inf)
    return np.clip(np.minimum(near, far) / config.border_scale, 0.0, 1.0)


def _rank_pairs(
    p, s, n, vps, region, fallback, spec, table_z, rng, config, pairs
) -> list[GraspCandidate]:
    """:func:`plan_grasps` from its contact ``pairs`` on
    (:func:`~affsim.sim.contact_pairs.antipodal_pairs`' arrays):
    poses, checks, ranking."""
    pi, qi, pos_q, axis, cosines, kind = pairs
    virtual = qi < 0
    angle = np.arccos(np.clip(cosines, -1.0, 1.0))
    antipodal = np.clip(1.0 - angle / np.deg2rad(config.friction_deg), 0.0, 1.0)
    # A guessed contact's friction cone is unknown: rank it as the cone's edge.
    antipodal[virtual] = 0.0
    region_term = 0.5 * (s[pi] + np.where(virtual, s[pi], s[qi]))
    w_reg = s[region][:, None] if s[region].sum() > 0 else np.ones((len(region), 1))
    centroid = (p[region] * w_reg).sum(axis=0) / w_reg.sum()
    spread = max(float(np.sqrt(((p[region] - centroid) ** 2).sum(axis=1).mean())), 0.01)
    mid = 0.5 * (p[pi] + pos_q)
    dist = np.linalg.norm(pos_q - p[pi], axis=1)  # the pads close along this chord
    dirs, ok = _approaches(axis, mid, p.mean(axis=0), vps, config.n_approaches, rng)
    pair_a, slot = np.nonzero(ok)
    approach = dirs[pair_a, slot]
    y = axis[pair_a] - np.einsum("kj,kj->k", axis[pair_a], approach)[:, None] * approach
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    rot_a = np.stack([np.cross(y, approach), y, approach], axis=2)  # columns: hand x, y, z
    offsets = np.asarray(config.depth_offsets, dtype=float)
    pair = np.repeat(pair_a, len(offsets))
    rot = np.repeat(rot_a, len(offsets), axis=0)
    shift = np.tile(offsets, len(pair_a))
    # A sheet is pinched at its free edge: a TCP pushed deeper would put the
    # pads past it (tried on hats: fewer held), so sheets keep the shifts back.
    keep = (shift <= 0) | (kind[pair] == 0)
    pair, rot, shift = pair[keep], rot[keep], shift[keep]
    tcp = mid[pair] + shift[:, None] * rot[:, :, 2]
    width = np.minimum(dist[pair] + config.opening_margin, spec.max_opening)

    # The table check uses the true hand (no noise margin): its clearance is its own margin.
    true_boxes = hand_boxes(spec, width, config.approach_distance, 0.0)
    corners_z = tcp[:, None, 2] + np.einsum("kj,kcj->kc", rot[:, 2], box_corners(true_boxes))
    above = corners_z.min(axis=1) >= table_z + config.table_clearance
    tcp, rot, width, pair = tcp[above], rot[above], width[above], pair[above]
    boxes = hand_boxes(spec, width, config.approach_distance, config.collision_margin)
    if len(tcp) == 0:
        return []
    terms = {
        "region": region_term[pair],
        "antipodal": antipodal[pair],
        "above": 0.5 * (1.0 - rot[:, 2, 2]),
        "centroid": np.exp(-np.linalg.norm(tcp - centroid, axis=1) / spread),
    }
    weights = config.weights
    total = sum(weights.values())
    partial = sum(weights[t] * terms[t] for t in terms) / total  # no clearance, border yet
    # Collision checks dominate the run time: check in rank order until the pool is full.
    order = np.argsort(-partial, kind="stable")[: config.max_checks]
    pool = np.zeros(0, dtype=np.int64)
    for start in range(0, len(order), 64):
        chunk = order[start : start + 64]
        pool = np.concatenate([pool, chunk[~collide(p, tcp[chunk], rot[chunk], boxes[chunk])]])
        if len(pool) >= config.pool:
            break
    pool = pool[: config.pool]
    if len(pool) == 0:
        return []
    tcp, rot, width, pair = tcp[pool], rot[pool], width[pool], pair[pool]
    terms = {t: v[pool] for t, v in terms.items()}
    # What the fingers will really touch decides "in the region": the worse side
    # counts, and a side that touches nothing observed keeps its seed contact's score.
    loc = hand_frame(p, tcp, rot)
    pads, off = pad_scores(
        p,
        s,
        tcp,
        rot,
        width,
        spec,
        config.contact_depth,
        config.threshold,
        loc=loc,
        margin=np.where(qi[pair] >= 0, config.pad_margin, 0.0),
    )
    seed_region = terms["region"][:, None]
    terms["region"] = np.nanmin(np.where(np.isnan(pads), seed_region, pads), axis=1)
    # One contact off the region fails a grasp: poses whose fingers are
    # predicted to touch region points only come first, best quality first.
    pure = np.where(np.isnan(pads), seed_region >= config.threshold, ~off).all(axis=1)
    clear = clearance(p, tcp, rot, boxes[pool], width, spec, config.clearance_scale, loc)
    terms["clearance"] = np.minimum(clear, config.clearance_scale) / config.clearance_scale
    terms["border"] = _border_term(p, s, pi, qi, pair, config)
    # A guessed far side is predicted in the region only with room round its
    # seed: at a hat's brim, 3-5 mm from the unseen crown below, round guesses
    # ranked first and the far pad met the crown.
    pure &= (qi[pair] >= 0) | (terms["border"] >= config.virtual_border)
    quality = sum(weights[t] * terms[t] for t in GRASP_TERMS) / total
    cos_nms = np.cos(np.deg2rad(config.nms_angle_deg))
    chosen: list[int] = []
    for c in np.lexsort((-quality, ~pure)):
        if all(
            np.linalg.norm(tcp[c] - tcp[o]) > config.nms_distance
            or rot[c, :, 2] @ rot[o, :, 2] < cos_nms
            for o in chosen
        ):
            chosen.append(int(c))
            if len(chosen) == config.k:
                break
    return [
        GraspCandidate(
            pose=GraspPose(tcp[c].copy(), rot[c].copy(), float(width[c])),
            quality=float(quality[c]),
            contact_indices=(int(pi[pair[c]]), int(qi[pair[c]])),
            contact_points=np.stack([p[pi[pair[c]]], pos_q[pair[c]]]),
            terms={t: float(terms[t][c]) for t in GRASP_TERMS},
            region_fallback=fallback,
            predicted_pure=bool(pure[c]),
        )
        for c in chosen
    ]


def grasp_region_hit(
    contact_points: np.ndarray,
    points: np.ndarray,
    scores: np.ndarray,
    *,
    threshold: float = 0.5,
    max_distance: float = 0.01,
) -> float:
    """Share of contacts that land in a region, in [0, 1].

    Each contact counts when its nearest cloud point lies within
    ``max_distance`` and scores ``>= threshold`` (e.g. the ground-truth mask
    on a dense sample of the object).

    Args:
        contact_points: (C, 3) contact positions (e.g. ``GraspCandidate.contact_points``).
        points: (N, 3) reference cloud.
        scores: (N,) region scores or a 0/1 mask.
    """
    c = check_cloud(contact_points)
    p = check_cloud(points)
    s = check_planner_scores(scores, len(p))
    d, i = cKDTree(p).query(c)
    return float(np.mean((d <= max_distance) & (s[i] >= threshold)))
