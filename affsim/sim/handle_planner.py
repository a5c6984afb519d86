"""Pull-grasp planner: grasp a handle that stands off a face, to pull the part it is on (pure numpy).

A door, drawer or lid is pulled by what stands proud of its face: a bar, a
lever, a knob, an edge grip.  The antipodal planner (:func:`affsim.sim.planner.plan_grasps`)
seldom finds such a grasp: from above, the underside of a lever is unseen, and
a closing axis through the handle toward the face puts the palm into it.  This
planner reads the same inputs (the observed cloud, per-point region scores,
camera positions) and proposes the grasp a person would: the approach
straight into the face, the pads closing across the handle in the plane of
the face, the fingertips clear of it.

For each sampled region point: the face behind it is the plane fitted to
every observed point within ``face_radius`` (a handle is small beside its
face, so the fit is the face's); a point standing at least ``min_proud``
off that plane is on a handle.  The region points off the face around it are
the handle; its long axis in the face's plane (principal axis) sets the
closing axis across it, its observed extent across that axis the opening,
and its front (the highest point off the face) how deep the pads go.  The
poses are collision-checked against the cloud with the hand's boxes and
ranked: predicted to touch region points only first, then by the pads'
region score, how far the handle stands off and closeness to the handle's
middle.  Like every planner here it reads no ground truth, so the oracle and
every model are planned for alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from affsim.sim.grasp_pose import GraspPose, GripperSpec
from affsim.sim.hand_geometry import box_corners, clearance, collide, hand_boxes, pad_scores
from affsim.sim.normals import check_positive, prepare_cloud, select_region
from affsim.sim.planner import GraspCandidate

__all__ = ["HANDLE_TERMS", "HandlePlannerConfig", "plan_handle_grasps"]

HANDLE_TERMS = ("region", "proud", "central", "square", "clearance")


@dataclass(frozen=True)
class HandlePlannerConfig:
    """Parameters of :func:`plan_handle_grasps` (lengths in metres)."""

    threshold: float = 0.5  # a point is in the region when its score is >= this
    min_region_points: int = 5  # fewer region points: fall back to the top scores
    fallback_fraction: float = 0.05  # share of the cloud taken as the fallback region
    # Region points tried as seeds: a handle is a few percent of a door's region,
    # so many (each costs one neighbourhood fit).
    n_samples: int = 1024
    # Neighbourhood of the face's fit: a 4096-point cloud of a 2 m door has its
    # points 2-3 cm apart, so it reaches past the handle to the face around it.
    face_radius: float = 0.12
    face_cos: float = 0.9  # points whose normal is this close to the face's lie on it
    max_face_gap_deg: float = 170.0  # the face must surround a handle: no wider gap around it
    face_band: float = 0.005  # the face's own points lie this close to its level (its plane fit)
    # The face lies where this share of the face-facing neighbours is farther
    # from the seed: the median, so that a door standing 4 cm proud of a
    # cabinet's front is not taken for a handle standing off the cabinet.
    face_quantile: float = 0.5
    min_proud: float = 0.012  # a handle stands at least this far off its face
    # Region points this close to the seed make up its handle: as far as the hand
    # spans, so a long bar seen near its end is still measured along its length.
    handle_radius: float = 0.1
    section: float = 0.02  # the handle's cross-section is measured within this along its axis
    # The TCP goes this far behind the handle's front: past a bar's widest line.
    # (0.6 of the standoff, to close behind a knob, was tried: Door 85 -> 62%.)
    grip_depth: float = 0.02
    knob_width: float = 0.045  # a handle at least this wide across is a knob ...
    knob_depth: float = 0.035  # ... and the TCP goes this far behind its front
    tip_clearance: float = 0.006  # the fingertips stay this far off the face
    # opening = the handle's observed width + this: a knob is seen on one side, so
    # its observed width is short of its diameter.
    opening_margin: float = 0.03
    # Narrowest opening: a 4096-point cloud shows a lever as a few points on its
    # top, so the observed width is short; the pads close from wide anyway.
    min_width: float = 0.05
    approach_distance: float = 0.10  # palm box swept back this far: the path from the pre-grasp
    collision_margin: float = 0.001
    table_clearance: float = 0.003  # every hand corner stays this far above the table
    contact_depth: float = 0.003  # as GraspPlannerConfig.contact_depth
    proud_scale: float = 0.04  # standing off this far saturates the "proud" term
    square_floor: float = 0.9  # a face whose normals' mean is this short scores 0 on "square"
    clearance_scale: float = 0.01  # free space round the hand at which "clearance" saturates
    normal_k: int = 16
    k: int = 10  # candidates returned at most
    nms_distance: float = 0.01  # returned candidates' TCPs differ by this at least

    def __post_init__(self) -> None:
        if not 0.0 < self.threshold <= 1.0:
            raise ValueError(f"threshold must be in (0, 1], got {self.threshold!r}")
        if not 0.0 < self.face_quantile < 1.0:
            raise ValueError(f"face_quantile must be in (0, 1), got {self.face_quantile!r}")
        check_positive(self, "min_region_points", "n_samples", "face_radius", "min_proud", "handle_radius")
        check_positive(self, "knob_width", "knob_depth")
        check_positive(self, "section", "grip_depth", "opening_margin", "min_width", "proud_scale", "k")


def _face(p: np.ndarray, n: np.ndarray, tree: cKDTree, i: int, cfg: HandlePlannerConfig):
    """(unit face normal toward the seed's side, the seed's height off the face,
    how alike the face's normals are: the length of their mean, in (0, 1]) or None.

    The face is the dominant orientation of the neighbours' normals; of its two
    sides (a door's two faces both lie within reach of a lever on one) it is
    the one whose points the seed stands in front of, and its normal is their
    mean normal.  (The plane through them was tried: Refrigerator 93 -> 67%,
    its edge handles stand on narrow door stiles.)  None where the face does not surround the seed (seen from
    the seed, its points leave a gap wider than ``max_face_gap_deg``): a seed
    at a door's edge (a 180 degree gap) or a cabinet's corner stands off one
    face only because it is on another.
    """
    nb = np.asarray(tree.query_ball_point(p[i], cfg.face_radius), dtype=np.int64)
    if len(nb) < 8:
        return None
    _, vecs = np.linalg.eigh(n[nb].T @ n[nb])
    axis = vecs[:, 2]
    best = None
    for sign in (1.0, -1.0):
        on = nb[n[nb] @ (sign * axis) > cfg.face_cos]
        if len(on) < 4:
            continue
        f = n[on].mean(axis=0)
        flat = float(np.linalg.norm(f))  # 1: every face normal alike
        f /= flat
        h = float(np.quantile((p[i] - p[on]) @ f, 1.0 - cfg.face_quantile))
        if best is None or h > best[1]:
            best = (f, h, on, flat)
    if best is None:
        return None
    f, h, on, flat = best
    # Refine the normal by the plane through the face's points at the face's own
    # level (not a knob's or backplate's front, which face the same way): the
    # estimated normals of a sparse cloud tilt by 10-20 degrees.
    level = (p[on] - p[i]) @ f + h
    band = on[np.abs(level) < cfg.face_band]
    if len(band) >= 12:
        w, vecs = np.linalg.eigh(np.cov((p[band] - p[band].mean(axis=0)).T))
        if w[1] > 9.0 * w[0]:  # a plane, not a strip of points
            g = vecs[:, 0] if vecs[:, 0] @ f > 0 else -vecs[:, 0]
            if g @ f > cfg.face_cos:
                f = g
                h = float(np.quantile((p[i] - p[on]) @ f, 1.0 - cfg.face_quantile))
    rel = p[on] - p[i]
    u = np.cross(f, [0.0, 0.0, 1.0]) if abs(f[2]) < 0.9 else np.cross(f, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    angle = np.sort(np.arctan2(rel @ np.cross(f, u), rel @ u))
    gaps = np.diff(np.concatenate([angle, angle[:1] + 2 * np.pi]))
    if float(gaps.max()) > np.deg2rad(cfg.max_face_gap_deg):
        return None
    return f, h, flat


def plan_handle_grasps(
    points: np.ndarray,
    scores: np.ndarray,
    *,
    rng: np.random.Generator,
    spec: GripperSpec = GripperSpec(),
    table_z: float = 0.0,
    normals: np.ndarray | None = None,
    viewpoints: np.ndarray | None = None,
    config: HandlePlannerConfig = HandlePlannerConfig(),
) -> list[GraspCandidate]:
    """Grasps across the handles in the scored region, approaching into their face.

    Args:
        points: (N, 3) observed points, world frame.
        scores: (N,) region scores in [0, 1].
        rng: picks the seeds when the region is larger than ``config.n_samples``.
        spec: gripper geometry.
        table_z: height of the table top.
        normals, viewpoints: as :func:`affsim.sim.planner.plan_grasps`.
        config: planner parameters.

    Returns:
        At most ``config.k`` collision-free candidates, best first; their
        ``terms`` are :data:`HANDLE_TERMS`; empty when nothing in the region
        stands off a face within the hand's opening.
    """
    p, s, n, _ = prepare_cloud(points, scores, rng, normals, viewpoints, config.normal_k)
    region, fallback = select_region(s, config.threshold, config.min_region_points, config.fallback_fraction)
    seeds = np.sort(rng.choice(region, size=min(config.n_samples, len(region)), replace=False))
    tree = cKDTree(p)
    region_tree = cKDTree(p[region])
    tip = spec.fingertip_z + config.tip_clearance  # the TCP's least height off the face
    widest = spec.max_opening - config.opening_margin
    poses, proud_of, central_of, seed_of, square_of = [], [], [], [], []
    for i in seeds:
        face = _face(p, n, tree, int(i), config)
        if face is None or face[1] < config.min_proud:
            continue
        f, proud, alike = face
        base = -proud
        near = region[np.asarray(region_tree.query_ball_point(p[i], config.handle_radius), dtype=np.int64)]
        height = (p[near] - p[i]) @ f - base  # off the face
        # What stands at least half as far off as the seed: a lever without the
        # backplate it is mounted on (which would tilt its axis).
        handle = p[near[height >= max(0.75 * config.min_proud, 0.5 * proud)]]
        rel = handle - p[i]
        flat = rel - np.outer(rel @ f, f)
        if len(handle) >= 3:
            _, vecs = np.linalg.eigh(np.cov(flat.T) + 1e-12 * np.eye(3))
            a = vecs[:, 2] - (vecs[:, 2] @ f) * f
        else:
            a = np.cross(f, [0.0, 0.0, 1.0]) if abs(f[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        a /= np.linalg.norm(a)
        c = np.cross(f, a)
        # Closing across the handle; and for a handle short enough to span along
        # its axis too (a tab, a knob), along it as well: under a worktop only the
        # fingers beside a tab fit.
        for along_axis, across_axis in ((a, c), (c, a)):
            along = flat @ along_axis
            sec = np.abs(along) <= config.section
            # Its extent across, over all of it: a knob is round, and seen from one
            # side its points near the seed's section span a fraction of its disc.
            across = flat @ across_axis
            lo, hi = float(across.min()), float(across.max())
            if hi - lo > widest:
                continue  # not a handle the hand spans: a face, or the handle seen along its length
            front = float(((handle[sec] - p[i]) @ f - base).max())
            # A handle seen wider than knob_width across is a knob's disc: close behind
            # it, on its neck, where a pull holds it by its shape (on the disc's rim
            # the pads slid off: Door knobs 15 of 27).
            behind = config.knob_depth if hi - lo >= config.knob_width else config.grip_depth
            depth = max(front - behind, tip)
            if depth > front - 0.003:
                continue  # too shallow to get the pads round it without the tips on the face
            tcp = p[i] + (base + depth) * f + 0.5 * (lo + hi) * across_axis
            rot = np.stack([np.cross(across_axis, -f), across_axis, -f], axis=1)
            poses.append((tcp, rot, max(hi - lo + config.opening_margin, config.min_width)))
            proud_of.append(-base)
            span = max(float(np.abs(along).max()), 1e-3)
            central_of.append(1.0 - abs(float(np.median(along))) / span)
            seed_of.append(int(i))
            square_of.append(alike)
    if not poses:
        return []
    tcp = np.array([q[0] for q in poses])
    rot = np.array([q[1] for q in poses])
    width = np.minimum(np.array([q[2] for q in poses]), spec.max_opening)
    true_boxes = hand_boxes(spec, width, config.approach_distance, 0.0)
    corners_z = tcp[:, None, 2] + np.einsum("kj,kcj->kc", rot[:, 2], box_corners(true_boxes))
    ok = corners_z.min(axis=1) >= table_z + config.table_clearance
    boxes = hand_boxes(spec, width, config.approach_distance, config.collision_margin)
    ok[ok] = ~collide(p, tcp[ok], rot[ok], boxes[ok])
    if not ok.any():
        return []
    keep = np.flatnonzero(ok)
    tcp, rot, width = tcp[keep], rot[keep], width[keep]
    pads, off = pad_scores(p, s, tcp, rot, width, spec, config.contact_depth, config.threshold)
    touches = ~np.isnan(pads).any(axis=1)  # both pads meet something observed
    terms = {
        "region": np.where(touches, np.nan_to_num(pads).min(axis=1), 0.0),
        "proud": np.minimum(np.array(proud_of)[keep] / config.proud_scale, 1.0),
        "central": np.array(central_of)[keep],
        # How alike the face's normals are (1: a flat face): a face fitted across a
        # corner or a jamb tilts the approach.
        "square": np.clip((np.array(square_of)[keep] - config.square_floor) / (1.0 - config.square_floor), 0.0, 1.0),
    }
    # Free space round the fingers (saturating at clearance_scale): of two ways to
    # close on a tab, the one whose fingers pass nothing else.
    clear = clearance(p, tcp, rot, boxes[keep], width, spec, config.clearance_scale)
    terms["clearance"] = np.minimum(clear, config.clearance_scale) / config.clearance_scale
    pure = touches & ~off.any(axis=1)
    quality = (
        2.0 * terms["region"] + terms["proud"] + terms["central"] + 2.0 * terms["square"] + terms["clearance"]
    ) / 7.0
    chosen: list[int] = []
    for j in np.lexsort((-quality, ~pure)):
        if all(np.linalg.norm(tcp[j] - tcp[o]) > config.nms_distance for o in chosen):
            chosen.append(int(j))
            if len(chosen) == config.k:
                break
    return [
        GraspCandidate(
            pose=GraspPose(tcp[j].copy(), rot[j].copy(), float(width[j])),
            quality=float(quality[j]),
            contact_indices=(seed_of[keep[j]], -1),
            contact_points=np.stack([p[seed_of[keep[j]]], tcp[j]]),
            terms={t: float(terms[t][j]) for t in HANDLE_TERMS},
            region_fallback=fallback,
            predicted_pure=bool(pure[j]),
        )
        for j in chosen
    ]
