"""Contact pairs for a parallel-jaw grasp on an observed cloud (pure numpy).

The one job of this module: for sampled seed points of a region, the second
contact a pinch would close on.  Observed partners lie along the seed's
-normal; where the view shows none, a partner is guessed: at the far side of
a circle fitted to a round part (:func:`affsim.sim.normals.round_part_radius`),
or a guessed thickness behind a flat face seen at its free edge, a sheet
(:func:`affsim.sim.normals.sheet_edge`; a hat's brim, a bag's strap).
:func:`affsim.sim.planner.plan_grasps` turns the pairs into poses and ranks them.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from affsim.sim.normals import concave_face, round_part_radius, sheet_edge

__all__ = ["GUESSED_WALL", "TILTED_SHEET", "antipodal_pairs", "sheet_chords", "sheet_radius"]

TILTED_SHEET = 2  # pair kinds: 0 observed or round, 1 a sheet pinched square, 2 tilted,
GUESSED_WALL = 3  # 3 a wall of a guessed thickness behind a face seen from one side


def sheet_chords(normal: np.ndarray, tilt: float) -> np.ndarray:
    """(5, 3) closing directions into a sheet: along -normal, then tilted by
    ``tilt`` rad four ways (about the horizontal tangent and square to it);
    (1, 3), -normal alone, for ``tilt`` 0.

    The hand's palm is 20 cm across the closing axis: closing square to a
    level brim 9 cm above the table drives it into the table, however the
    hand comes in.  The pads' friction (1.2: a 50 degree cone) holds a pinch
    well off the normal, so tilted chords are offered too and the hand's fit
    decides; :func:`affsim.sim.planner.plan_grasps` ranks them only where no
    square pinch fits.
    """
    if tilt <= 0.0:
        return -normal[None]
    ref = np.array([0.0, 0.0, 1.0]) if abs(normal[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(normal, ref)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    tilted = [
        np.cos(tilt) * -normal + np.sin(tilt) * sign * e for e in (e1, e2) for sign in (1, -1)
    ]
    return np.stack([-normal, *tilted])


def sheet_radius(region: np.ndarray, cfg) -> float:  # cfg: a GraspPlannerConfig
    """The edge test's radius: ``cfg.sheet_radius``, or more on a sparse region.

    A bag's strap gets points 6 mm apart in a 4096-point view of the bag: a
    1.5 cm disc holds too few of them to tell an edge from a gap, so the disc
    grows to ``cfg.sheet_spacings`` times the region's median point spacing
    (0: never).
    """
    if len(region) < 2 or cfg.sheet_spacings <= 0:
        return cfg.sheet_radius
    spacing = float(np.median(cKDTree(region).query(region, k=2)[0][:, 1]))
    return max(cfg.sheet_radius, cfg.sheet_spacings * spacing)


def antipodal_pairs(p, n, seeds, in_region, cfg, max_distance, chunk=64):
    """Second contacts for each seed: observed ones along -normal, else a virtual one.

    An observed partner lies within ``line_radius`` of the line along the
    seed's -normal; region partners come first, and of those both the first
    surface behind the seed (a wall) and the last (the whole part: a ring, a
    handle with a hole).  A seed with no observed partner gets a virtual one
    when ``cfg.virtual_pairs``: a circle fitted to the visible region surface
    curving away behind it (:func:`affsim.sim.normals.round_part_radius`)
    puts the far contact at the circle's far side; failing that, a flat face
    near its visible edge (:func:`affsim.sim.normals.sheet_edge`) puts it
    ``cfg.sheet_thickness`` behind; failing that too (``cfg.wall_pairs``), a
    face that curves toward its normal (:func:`affsim.sim.normals.concave_face`)
    is taken for a wall ``cfg.wall_thickness`` thick (a bowl's wall below the
    rim, seen inside but not outside).

    Args:
        p, n: (N, 3) points and unit outward normals.
        seeds: (S,) indices of the first contacts.
        in_region: (N,) bool, the region's points.
        cfg: the :class:`affsim.sim.planner.GraspPlannerConfig`.
        max_distance: the widest observed pair, metres.

    Returns:
        seed indices (M,), partner indices (M,) (-1: virtual), partner
        positions (M, 3), unit closing axes (M, 3) from the seed toward the
        partner, (M,) cosine of the larger friction angle (1 for a virtual
        partner, whose normal is unknown), and (M,) int8 kind (0 observed or
        round, 1 a sheet pinched square, :data:`TILTED_SHEET` tilted,
        :data:`GUESSED_WALL` a guessed wall); the sheet and wall pairs come last.
    """
    cos_f = np.cos(np.deg2rad(cfg.friction_deg))
    virtual_max = min(max_distance + cfg.max_pair_margin - cfg.virtual_margin, cfg.max_virtual_width)
    out_i, out_j, out_q, out_t = [], [], [], []
    edge_radius = None  # sheet_radius(...), computed the first time a seed needs it
    for start in range(0, len(seeds), chunk):
        si = seeds[start : start + chunk]
        d = p[None] - p[si][:, None]  # (S, N, 3)
        depth = -np.einsum("snj,sj->sn", d, n[si])
        # the same sum as (d**2).sum(axis=2), a fifth of its time on (S, N, 3)
        dist = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2 + d[..., 2] ** 2)
        lateral2 = np.maximum(dist**2 - depth**2, 0.0)
        ok = (depth >= cfg.min_pair_distance) & (depth <= max_distance)
        ok &= (lateral2 <= cfg.line_radius**2) & (depth >= cos_f * dist)
        # The pads close along the chord: both normals must lie in its friction
        # cones.  (Closing along the normals' bisector instead loses more pairs
        # to noisy estimated normals than it gains on thin walls.)  Only the
        # few points near the seed's line need the chord (einsum on the
        # gathered rows gives the same floats as on the whole (S, N, 3)).
        rs, cs = np.nonzero(ok)
        chord = d[rs, cs] / np.maximum(dist[rs, cs], 1e-12)[:, None]
        ok[rs, cs] = np.einsum("mj,mj->m", chord, n[cs]) >= cos_f
        bonus = np.where(in_region, 0.0, 10.0)[None]
        near = np.argmin(np.where(ok, depth + bonus, np.inf), axis=1)
        far = np.argmin(np.where(ok, bonus - depth, np.inf), axis=1)
        rows_all = np.arange(len(si))
        found = ok[rows_all, near]
        distinct = found & (depth[rows_all, far] > depth[rows_all, near] + cfg.min_pair_distance)
        for sel, partner in ((found, near), (distinct, far)):
            rows = np.flatnonzero(sel)
            out_i.append(si[rows])
            out_j.append(partner[rows])
            out_q.append(p[partner[rows]])
            out_t.append(np.zeros(len(rows), dtype=np.int8))
        if not cfg.virtual_pairs:
            continue
        for r in np.flatnonzero(~found):
            radius = round_part_radius(
                d[r][in_region],
                n[si[r]],
                cfg.line_radius,
                cfg.virtual_gap,
                virtual_max / 2,
                cfg.virtual_roundness,
            )
            # Err wide: too narrow an opening drives the far finger into the unseen side.
            thickness = 2.0 * radius * cfg.virtual_inflation
            chords, pair_kind = -n[si[r]][None], 0
            if not np.isfinite(thickness) and cfg.sheet_pairs:
                if edge_radius is None:
                    edge_radius = sheet_radius(p[in_region], cfg)
                if sheet_edge(d[r], n[si[r]], edge_radius, cfg.sheet_flatness):
                    thickness = max(cfg.sheet_thickness, cfg.min_pair_distance)
                    chords = sheet_chords(n[si[r]], np.deg2rad(cfg.sheet_tilt_deg))
                    pair_kind = 1
            if (
                not np.isfinite(thickness)
                and cfg.wall_pairs
                and concave_face(d[r], n[si[r]], cfg.wall_radius, cfg.wall_sag)
            ):
                thickness, pair_kind = max(cfg.wall_thickness, cfg.min_pair_distance), GUESSED_WALL
            if cfg.min_pair_distance <= thickness <= virtual_max:
                out_i.append(np.full(len(chords), si[r]))
                out_j.append(np.full(len(chords), -1))
                out_q.append(p[si[r]] + thickness * chords)
                out_t.append(np.where(np.arange(len(chords)) > 0, TILTED_SHEET, pair_kind))
    pi, qi, pos_q = np.concatenate(out_i), np.concatenate(out_j), np.concatenate(out_q)
    kind = np.concatenate(out_t).astype(np.int8)
    # Sheet pairs last: the pairs before them, and the approach phases drawn
    # for those, stay what they are on a cloud with no sheet.
    order = np.argsort(kind, kind="stable")
    pi, qi, pos_q, kind = pi[order], qi[order], pos_q.reshape(-1, 3)[order], kind[order]
    axis = pos_q - p[pi]
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    cos_q = np.where(qi >= 0, np.einsum("mj,mj->m", axis, n[qi]), 1.0)
    cosines = np.minimum(-np.einsum("mj,mj->m", axis, n[pi]), cos_q)
    return pi, qi, pos_q, axis, cosines, kind
