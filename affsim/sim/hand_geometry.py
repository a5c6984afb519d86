"""Parallel-jaw hand geometry against an observed cloud (pure numpy).

The one job of this module: the hand's finger and palm boxes for a batch of
grasp poses, and the tests the grasp planner (:mod:`affsim.sim.planner`) runs
on them: which poses put an observed point inside the hand, how much free
space is left around it, and what each finger will touch first when closing.
"""

from __future__ import annotations

import numpy as np

from affsim.sim.grasp_pose import GripperSpec

__all__ = ["box_corners", "clearance", "collide", "hand_boxes", "hand_frame", "pad_scores"]


def hand_boxes(spec: GripperSpec, width: np.ndarray, sweep: float, m: float) -> np.ndarray:
    """(K, 3, 2, 3) low/high corners of the finger boxes and the palm box, hand frame.

    The palm box is swept back by ``sweep`` and all boxes grow by ``m``.
    """
    half = width / 2
    k = len(width)
    lo, hi = np.empty((k, 3, 3)), np.empty((k, 3, 3))
    fx, z0, z1 = spec.finger_width / 2 + m, spec.palm_face_z - m, spec.fingertip_z + m
    for b, sign in ((0, 1.0), (1, -1.0)):
        y_in, y_out = sign * (half - m), sign * (half + spec.finger_thickness + m)
        lo[:, b] = np.stack([np.full(k, -fx), np.minimum(y_in, y_out), np.full(k, z0)], 1)
        hi[:, b] = np.stack([np.full(k, fx), np.maximum(y_in, y_out), np.full(k, z1)], 1)
    px, py, pz = spec.palm_size
    lo[:, 2] = [-px / 2 - m, -py / 2 - m, spec.palm_face_z - pz - sweep - m]
    hi[:, 2] = [px / 2 + m, py / 2 + m, spec.palm_face_z + m]
    return np.stack([lo, hi], axis=2)


def hand_frame(p, tcp, rot):
    """(K, N, 3) float32 cloud points in each hand frame."""
    rot32 = rot.astype(np.float32)
    shift = np.matmul(tcp.astype(np.float32)[:, None], rot32)  # (K, 1, 3)
    # One (N, 3) @ (3, 3K) product instead of K stacked (N, 3) @ (3, 3): half
    # the time, the same floats (each entry is the same 3-term dot product).
    k = len(rot32)
    flat = p.astype(np.float32) @ rot32.transpose(1, 0, 2).reshape(3, 3 * k)  # (N, 3K)
    return np.ascontiguousarray(flat.reshape(len(p), k, 3).transpose(1, 0, 2)) - shift


def collide(p, tcp, rot, boxes, chunk=64):
    """(K,) whether any observed point lies inside one of the hand's boxes."""
    hit = np.zeros(len(tcp), dtype=bool)
    b32 = boxes.astype(np.float32)[..., None]  # (K, 3, 2, 3, 1)
    for s in range(0, len(tcp), chunk):
        loc = hand_frame(p, tcp[s : s + chunk], rot[s : s + chunk])
        ax, ay, z = np.abs(loc[..., 0]), np.abs(loc[..., 1]), loc[..., 2]
        f, pm = b32[s : s + chunk, 0], b32[s : s + chunk, 2]  # the fingers mirror in y
        finger = (ax <= f[:, 1, 0]) & (ay >= f[:, 0, 1]) & (ay <= f[:, 1, 1])
        finger &= (z >= f[:, 0, 2]) & (z <= f[:, 1, 2])
        palm = (ax <= pm[:, 1, 0]) & (ay <= pm[:, 1, 1]) & (z >= pm[:, 0, 2]) & (z <= pm[:, 1, 2])
        hit[s : s + chunk] = (finger | palm).any(axis=1)
    return hit


def clearance(p, tcp, rot, boxes, width, spec, cap=np.inf, loc=None):
    """(K,) distance from the hand's boxes to the nearest point not between the
    pads, or ``cap`` where that is farther (``min(distance, cap)``).

    A finite ``cap`` (the planner's clearance saturates at
    ``clearance_scale``) lets only points within ``cap`` of the boxes' joint
    bounding box reach the per-box distances: the same floats for those, and
    the rest are farther than ``cap`` (tested against the uncapped result).
    ``loc``: the cloud in each hand frame, (K, N, 3) float32, if the caller has it.
    """
    loc = hand_frame(p, tcp, rot) if loc is None else loc
    # Points between the pads are the grasped object, not an obstacle.
    between = (np.abs(loc[..., 0]) <= spec.finger_width / 2) & (
        np.abs(loc[..., 1]) < width[:, None] / 2
    )
    between &= (loc[..., 2] >= spec.palm_face_z) & (loc[..., 2] <= spec.fingertip_z)
    if np.isfinite(cap):
        # Outside the boxes' joint box grown by cap (and a rounding margin), a
        # point is farther than cap from every box along that axis alone.
        grow = cap * (1 + 1e-6) + 1e-9
        lo = boxes[:, :, 0].min(axis=1)[:, None] - grow  # (K, 1, 3)
        hi = boxes[:, :, 1].max(axis=1)[:, None] + grow
        k, i = np.nonzero(((loc >= lo) & (loc <= hi)).all(axis=2) & ~between)
    else:
        k, i = np.nonzero(~between)
    near = loc[k, i][:, None]  # (M, 1, 3)
    gap = np.maximum(np.maximum(boxes[k, :, 0] - near, near - boxes[k, :, 1]), 0.0)
    dist = np.sqrt(gap[..., 0] ** 2 + gap[..., 1] ** 2 + gap[..., 2] ** 2).min(axis=1)  # (M,)
    out = np.full(len(tcp), cap, dtype=np.float64)
    np.minimum.at(out, k, dist)
    return out


def pad_scores(p, s, tcp, rot, width, spec, delta, threshold=0.5, loc=None, margin=0.0):
    """What each finger will touch first: (K, 2) mean score (NaN where it
    touches nothing seen) and (K, 2) whether any of it scores below ``threshold``.

    Closing, a finger meets the points between the fingers that lie farthest
    out on its side, over its whole length (a bottle's lip above its neck, a
    mug's rim above its wall); behind the pad the finger is set back by
    ``spec.pad_thickness``, so a point there must lie that much farther out.
    Those within ``delta`` of the farthest are its contacts.  ``margin``: the
    pad is taken to reach this much farther toward the palm, for what a coarse
    convex piece or an unsampled edge just past it can add (a scalar, or (K,)
    per pose).  ``loc``: the
    cloud in each hand frame, (K, N, 3) float32, if the caller has it.
    """
    loc = hand_frame(p, tcp, rot) if loc is None else loc
    x, y, z = loc[..., 0], loc[..., 1], loc[..., 2]
    inside = (np.abs(x) <= spec.finger_width / 2) & (np.abs(y) < width[:, None] / 2)
    inside &= (z >= spec.palm_face_z) & (z <= spec.fingertip_z)
    base = spec.pad_base_z - np.broadcast_to(np.asarray(margin, dtype=np.float32), (len(tcp),))
    set_back = np.where(z < base[:, None], spec.pad_thickness, 0.0)
    out = np.full((len(tcp), 2), np.nan)
    off = np.zeros((len(tcp), 2), dtype=bool)
    for side, sign in enumerate((1.0, -1.0)):
        reach = np.where(inside & (sign * y > 0), sign * y - set_back, -np.inf)
        first = reach >= reach.max(axis=1, keepdims=True) - delta
        first &= np.isfinite(reach)
        count = first.sum(axis=1)
        total = (first * s[None]).sum(axis=1)
        out[:, side] = np.where(count > 0, total / np.maximum(count, 1), np.nan)
        off[:, side] = (first & (s[None] < threshold)).any(axis=1)
    return out, off


def box_corners(boxes: np.ndarray) -> np.ndarray:
    """(K, 24, 3) the 8 corners of each of the 3 boxes."""
    sel = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    c = boxes[:, :, sel, [0, 1, 2]]  # (K, 3, 8, 3): corner c picks lo/hi per axis
    return c.reshape(len(boxes), 24, 3)
