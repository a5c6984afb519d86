"""Success predicates and metrics of grasp and touch outcomes (pure functions)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from affsim import vocab
from affsim.sim.primitives import Contact, GraspResult, TouchResult


@dataclass(frozen=True)
class GraspScore:
    """Named success terms of one grasp.

    Attributes:
        success: lifted and held, with every finger contact inside the region.
        lifted_and_held: the physical outcome alone.
        contacts_in_region: fraction of finger contacts on region parts.
        all_contacts_in_region: every contact (at least one per finger) in the region.
    """

    success: bool
    lifted_and_held: bool
    contacts_in_region: float
    all_contacts_in_region: bool


def contacts_in_region(contacts: tuple[Contact, ...], affordance: str) -> float:
    """Fraction of contacts whose part carries ``affordance`` (0 with no contacts)."""
    a = vocab.canonical_affordance(affordance, allow_synonyms=False)
    if not contacts:
        return 0.0
    return float(np.mean([a in c.affordances for c in contacts]))


def score_grasp(result: GraspResult, affordance: str) -> GraspScore:
    """Grasp-v0's success: lifted and held, both fingers touching only the region."""
    frac = contacts_in_region(result.contacts, affordance)
    fingers = {c.finger for c in result.contacts}
    inside = frac == 1.0 and fingers == {0, 1}
    physical = bool(result.success)
    return GraspScore(physical and inside, physical, frac, inside)


def score_touch(result: TouchResult, affordance: str) -> bool:
    """Touch-v0's success: the first contact is on a part carrying ``affordance``.

    A stroke that started where no probe could be (``result.start_blocked``:
    below the table, inside the object or shut in one of its cavities) never
    succeeds.
    """
    a = vocab.canonical_affordance(affordance, allow_synonyms=False)
    if result.start_blocked:
        return False
    return bool(result.hit and result.contact is not None and a in result.contact.affordances)


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95% Wilson score interval of a success rate (0, 1 for n = 0)."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


# Motion an articulated task needs (affsim/Open-v0, affsim/Push-v0): a hinge's
# in radians, a slide's in metres, at most half the joint's range.
OPEN_MOTION = {"hinge": float(np.deg2rad(30.0)), "slide": 0.15}
PUSH_MOTION = {"hinge": float(np.deg2rad(10.0)), "slide": 0.05}


def required_motion(kind: str, joint_range: tuple[float, float], table: dict[str, float]) -> float:
    """How far a joint of ``kind`` must move to count: ``table[kind]``, or half its range if smaller."""
    if kind not in table:
        raise ValueError(f"joint kind must be one of {sorted(table)}, got {kind!r}")
    lo, hi = joint_range
    return float(min(table[kind], 0.5 * (hi - lo)))


def joint_motion(
    before: dict[str, float], after: dict[str, float], names: tuple[str, ...], *, opening_only: bool
) -> tuple[str, float]:
    """(the joint of ``names`` that moved most, its motion): ``after - before`` when
    ``opening_only`` (positive opens), else its magnitude.  ("", 0.0) for no names."""
    best, moved = "", -np.inf
    for name in names:
        d = after[name] - before[name]
        d = d if opening_only else abs(d)
        if d > moved:
            best, moved = name, d
    return (best, float(moved)) if best else ("", 0.0)
