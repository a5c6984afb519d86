"""Touch planner: a straight probe stroke into the scored region of an observed cloud.

Pure numpy.  Like the grasp planner (:mod:`affsim.sim.planner`, which
re-exports this one) it reads only the observed cloud and per-point region
scores, so the oracle and every model are planned for alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from affsim.sim.grasp_pose import GripperSpec
from affsim.sim.normals import check_positive, prepare_cloud, select_region


@dataclass(frozen=True)
class TouchPlannerConfig:
    """Parameters of :func:`plan_touch` (lengths in metres)."""

    threshold: float = 0.5  # a point is in the region when its score is >= this
    min_region_points: int = 5  # fewer region points than this: fall back to the top scores
    fallback_fraction: float = 0.05  # share of the cloud taken as the fallback region
    n_samples: int = 2000  # region points ranked at most (a random subset beyond)
    max_checks: int = 256  # ranked candidates checked for line of sight at most
    smooth_k: int = 16  # neighbours for the smoothed score and the border test
    border_scale: float = 0.02  # distance from the region border at which "inside" saturates
    los_margin: float = 0.002  # free space around the probe along its path
    end_margin: float = 0.008  # points this close to the target (along the path) are the target
    contact_depth: float = 0.002  # points this close to the first contact are touched too
    table_clearance: float = 0.005  # the start stays this far above the table (plus the probe)
    flip_penalty: float = 0.1  # cost of coming from the side opposite the estimated normal
    normal_k: int = 16  # neighbours for normal estimation when normals are not given

    def __post_init__(self) -> None:
        if not 0.0 < self.threshold <= 1.0:
            raise ValueError(f"threshold must be in (0, 1], got {self.threshold!r}")
        if not 0.0 < self.fallback_fraction <= 1.0:
            raise ValueError(f"fallback_fraction must be in (0, 1], got {self.fallback_fraction!r}")
        check_positive(self, "min_region_points", "n_samples", "max_checks", "smooth_k")
        check_positive(self, "border_scale", "end_margin", "contact_depth", "normal_k")
        if self.los_margin < 0 or self.table_clearance < 0 or self.flip_penalty < 0:
            raise ValueError(
                f"margins must be >= 0, got los_margin={self.los_margin!r}, table_clearance={self.table_clearance!r}, flip_penalty={self.flip_penalty!r}"
            )


@dataclass(frozen=True, eq=False)
class TouchCandidate:
    """A planned touch (press, push, poke).

    Attributes:
        point: (3,) where the probe first meets the surface.
        direction: (3,) unit direction of the stroke, into the surface.
        start: (3,) where the stroke starts, ``standoff`` back from ``point``.
        index: index into the cloud of the point touched.
        quality: ranking value in [0, 1] (smoothed score, distance from the
            region's border, not on an edge, centrality), less ``flip_penalty``
            when the stroke comes from the side opposite the estimated normal.
        region_fallback: True when the top-scoring points stood in for the region.
    """

    point: np.ndarray
    direction: np.ndarray
    start: np.ndarray
    index: int
    quality: float
    region_fallback: bool = False


def plan_touch(
    points: np.ndarray,
    scores: np.ndarray,
    *,
    rng: np.random.Generator,
    normals: np.ndarray | None = None,
    viewpoints: np.ndarray | None = None,
    standoff: float = 0.1,
    table_z: float = 0.0,
    spec: GripperSpec = GripperSpec(),
    config: TouchPlannerConfig = TouchPlannerConfig(),
) -> TouchCandidate | None:
    """A point well inside the region, reachable in a straight stroke along -normal.

    Candidates are ranked by the score smoothed over neighbours, the distance
    from the region's border, not lying on an edge of the visible surface and
    closeness to the region's centroid; the best whose stroke from
    ``point + standoff * normal`` starts above the table and passes no other
    observed point closer than the probe radius plus ``los_margin`` plus 0.7
    of the cloud's median point spacing (points
    within ``end_margin`` of the target along the stroke are its own surface)
    and whose first contact (the points the probe tip meets first) lies all
    in the region wins.  Each point is also tried from the other side (at ``flip_penalty``)
    because estimated normals can face inward.

    Args:
        points: (N, 3) observed points, world frame.
        scores: (N,) region scores in [0, 1].
        rng: picks the ranked subset when the region is larger than ``n_samples``.
        normals: (N, 3) outward normals, or ``None`` to estimate them.
        viewpoints: (3,) or (V, 3) camera positions (orient normals), or ``None``.
        standoff: stroke length before the contact, > 0.
        table_z: height of the table top.
        spec: gripper geometry (its probe radius).
        config: planner parameters.

    Returns:
        The best touch, or ``None`` when no region point can be reached.
    """
    if not standoff > 0:
        raise ValueError(f"standoff must be positive, got {standoff!r}")
    p, s, n, _ = prepare_cloud(points, scores, rng, normals, viewpoints, config.normal_k)
    region, fallback = select_region(
        s, config.threshold, config.min_region_points, config.fallback_fraction
    )
    outside = np.ones(len(p), dtype=bool)
    outside[region] = False
    if len(region) > config.n_samples:
        region = np.sort(rng.choice(region, size=config.n_samples, replace=False))
    tree = cKDTree(p)
    kk = min(config.smooth_k, len(p))
    dnb, inb = tree.query(p[region], k=kk)
    dnb, inb = dnb.reshape(len(region), kk), inb.reshape(len(region), kk)
    smooth = s[inb].mean(axis=1)
    # A point on a border (of the region or of the visible surface) has its neighbours on one side.
    offset = np.linalg.norm(p[inb].mean(axis=1) - p[region], axis=1)
    edge = np.clip(1.0 - 2.0 * offset / np.maximum(dnb.max(axis=1), 1e-9), 0.0, 1.0)
    if outside.any():
        d_out, _ = cKDTree(p[outside]).query(p[region])
        inside = np.minimum(d_out / config.border_scale, 1.0)
    else:
        inside = np.ones(len(region))
    centre = p[region].mean(axis=0)
    spread = max(float(np.linalg.norm(p[region] - centre, axis=1).max()), 1e-3)
    central = 1.0 - np.linalg.norm(p[region] - centre, axis=1) / spread
    value = (smooth + inside + 0.5 * edge + 0.5 * central) / 3.0  # in [0, 1]

    # Each point twice: along its normal, then (penalised) from the other side.
    cand_value = np.concatenate([value, value - config.flip_penalty])
    cand_sign = np.concatenate([np.ones(len(region)), -np.ones(len(region))])
    cand_idx = np.concatenate([region, region])
    # A sparse cloud leaves gaps between samples a stroke could pass the probe
    # through; a surface can lie ~0.7 spacings from its nearest sample.
    spacing = float(np.median(tree.query(p, k=2)[0][:, 1])) if len(p) > 1 else 0.0
    clear_r = spec.probe_radius + config.los_margin + 0.7 * spacing
    for c in np.argsort(-cand_value, kind="stable")[: config.max_checks]:
        i, out = cand_idx[c], cand_sign[c] * n[cand_idx[c]]
        if p[i, 2] + standoff * out[2] < table_z + spec.probe_radius + config.table_clearance:
            continue
        rel = p - p[i]
        t = rel @ out  # height above the target along the stroke
        lateral2 = np.maximum((rel**2).sum(axis=1) - t**2, 0.0)
        near_axis = lateral2 <= clear_r**2
        if (near_axis & (t > config.end_margin) & (t <= standoff)).any():
            continue
        # The probe meets the highest surface points near the target first; they
        # must all be in the region (a handle's edge hides the panel behind it).
        tip = near_axis & (lateral2 <= spec.probe_radius**2) & (t > -config.end_margin)
        tip[i] = True
        first = tip & (t >= t[tip].max() - config.contact_depth)
        if outside[first].any():
            continue
        j = int(np.flatnonzero(tip)[np.argmax(t[tip])])
        point = p[i] + max(float(t[j]), 0.0) * out
        return TouchCandidate(
            point=point,
            direction=-out,
            start=point + standoff * out,
            index=j,
            quality=float(cand_value[c]),
            region_fallback=fallback,
        )
    return None
