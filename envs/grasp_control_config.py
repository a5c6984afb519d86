"""The configuration of affsim/GraspControl-v0/v1: its control kwargs and constants.

The one job of this module: :class:`ControlConfig` (the kwargs that
:class:`affsim.envs.grasp_control.GraspControlEnv` takes besides those of
:class:`affsim.envs.config.EnvConfig`), its validation bounds, and the names
of the env's action size, score modes, reward terms and gripper observation
entries.  :mod:`affsim.envs.grasp_control` re-exports all of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from affsim.checks import check_bool, check_float
from affsim.sim.primitives import GraspConfig

__all__ = ["CONTROL_DIM", "GRIPPER_KEYS", "SCORE_MODES", "TERMS", "ControlConfig"]

CONTROL_DIM = 5  # [translation (3), rotation about the approach (1), fingers (1)]
SCORE_MODES = ("none", "gt", "predictor")
TERMS = ("reach", "contact_in_region", "lift", "success")
GRIPPER_KEYS = ("gripper_position", "gripper_approach", "gripper_closing_axis", "gripper_opening")
_GRASP = GraspConfig()  # Grasp-v0's primitive: its lift and hold thresholds are the defaults here
# ControlConfig's numbers: (low, high, low open?, unit); all must be finite.  The
# upper bounds are far past any useful setting, below the ones that break the
# episode (a hand that jumps through the object, a target that never lifts).
_CONTROL_BOUNDS: dict[str, tuple[float, float | None, bool, str]] = {
    "control_hz": (0.5, 100.0, False, "Hz"),
    "max_translation": (0.0, 0.2, True, "m"),
    "max_rotation": (0.0, math.pi, True, "rad"),
    "max_lead": (0.0, 0.2, True, "m"),
    "start_height": (0.0, 0.5, False, "m"),
    "start_jitter": (0.0, 0.5, False, "m"),
    "min_lift": (0.0, 0.5, True, "m"),
    "hold_time": (0.0, 10.0, False, "s"),
    "lift_target": (0.0, 0.5, True, "m"),
    "reach_scale": (0.0, 1.0, True, "m"),
    "reach_weight": (0.0, None, False, ""),
    "contact_weight": (0.0, None, False, ""),
    "lift_weight": (0.0, None, False, ""),
    "success_bonus": (0.0, None, False, ""),
}


@dataclass(frozen=True)
class ControlConfig:
    """The control kwargs of affsim/GraspControl-v0 (the others are :class:`EnvConfig`'s)."""

    # Per-point "scores" observation: "none", "gt" (the true region) or "predictor".
    scores: str = "none"
    # Actions per simulated second; dt is the nearest whole number of physics steps.
    control_hz: float = 10.0
    max_translation: float = 0.02  # m the TCP target moves per step at |action| = 1
    max_rotation: float = 0.25  # rad the hand turns about its approach per step at |action| = 1
    # m the TCP target may lead the hand: bounds how hard the weld pushes it into contact.
    max_lead: float = 0.02
    start_height: float = 0.08  # m from the observed cloud's top to the starting TCP
    start_jitter: float = 0.02  # m: the start's xy is drawn in [-j, j]^2 around the cloud's centre
    # Grasp-v0's thresholds: the rise that counts as lifted (m) and the hold (s).
    min_lift: float = _GRASP.min_lift
    hold_time: float = _GRASP.hold_time
    lift_target: float = _GRASP.lift_height  # m of rise at which the lift term saturates
    reach_scale: float = 0.05  # m: reach = 1 - tanh(pad distance / reach_scale)
    # Reward weights of the dense terms, each term in [0, 1] ...
    reach_weight: float = 0.25
    contact_weight: float = 0.25
    lift_weight: float = 0.5
    # ... and of success: at least (max episode steps) x (the dense weights' sum), so
    # succeeding (which ends the episode) always pays more than hovering near the region.
    success_bonus: float = 50.0
    # How the fingers action maps to the finger actuators' target.  False (-v0): an
    # opening of 0..max_opening (10 cm), so a closed hand squeezes only kp x the object's half-width
    # (~8 N on a 4 cm handle).  True (-v1): -1..1 spans the target from the planner's
    # squeeze target (closed past zero: the 40 N force limit, as affsim.sim.primitives.grasp
    # squeezes) to fully open, so what an agent can hold matches what the planner holds.
    squeeze: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "squeeze", check_bool("squeeze", self.squeeze))
        if self.scores not in SCORE_MODES:
            raise ValueError(f"scores must be one of {SCORE_MODES}, got {self.scores!r}")
        for name, (low, high, low_open, unit) in _CONTROL_BOUNDS.items():
            value = check_float(name, getattr(self, name), low, high, low_open=low_open, unit=unit)
            object.__setattr__(self, name, value)
