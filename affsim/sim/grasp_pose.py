"""Gripper geometry and grasp poses (pure numpy; shared by planner and physics).

Hand frame convention (Franka-hand-like parallel-jaw gripper):

* origin at the tool centre point (TCP): the midpoint between the two finger
  pads' centres;
* +z is the approach direction, pointing from the palm toward the object;
* +y is the closing axis: the fingers move along +-y;
* x completes a right-handed frame (the pads' width direction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GripperSpec:
    """Dimensions of the parallel-jaw gripper, metres.

    Attributes:
        max_opening: largest distance between the pads: 10 cm, wider than a
            Franka hand's 8 cm so that wine and squat bottle bodies (7.5-9 cm)
            fit a wrap grasp (issue 14: Bottle 83 -> see RESULTS *oracle*).
            Pass 0.08 for the Franka's.
        finger_length: from the palm face to the fingertip, along z.
        finger_thickness: finger size along the closing axis.
        finger_width: finger size along x.
        pad_length: contact pad size along z, at the fingertip.
        pad_thickness: how far the pad stands proud of the finger's inner
            face: above the pad the finger is set back by this, so a wall
            pinched below a flared rim is touched by the pads only.
        palm_size: (x, y, z) full size of the palm box behind the fingers.
        probe_radius: radius of the touch probe's tip sphere.
    """

    max_opening: float = 0.10
    finger_length: float = 0.05
    finger_thickness: float = 0.012
    finger_width: float = 0.02
    pad_length: float = 0.022
    pad_thickness: float = 0.004
    palm_size: tuple[float, float, float] = (0.05, 0.2, 0.06)
    probe_radius: float = 0.004

    def __post_init__(self) -> None:
        if not 0 < self.max_opening < self.palm_size[1]:
            raise ValueError(f"max_opening must be in (0, palm width), got {self.max_opening}")
        if not 0 < self.pad_thickness < self.finger_thickness:
            raise ValueError(
                f"pad_thickness must be in (0, finger_thickness={self.finger_thickness}), got {self.pad_thickness}"
            )

    @property
    def pad_center_z(self) -> float:
        """z of the pads' centres in the hand frame (0: the TCP is between them)."""
        return 0.0

    @property
    def fingertip_z(self) -> float:
        """z of the fingertips (beyond the TCP along the approach)."""
        return self.pad_length / 2

    @property
    def pad_base_z(self) -> float:
        """z where the pad ends toward the palm; from there back the finger is set back."""
        return self.fingertip_z - self.pad_length

    @property
    def palm_face_z(self) -> float:
        """z of the palm's front face (behind the TCP)."""
        return self.fingertip_z - self.finger_length


@dataclass(frozen=True)
class GraspPose:
    """A grasp: where the TCP goes, how the hand is turned, how wide it opens.

    Attributes:
        position: (3,) TCP position, world frame.
        rotation: (3, 3) hand orientation; columns are the hand's x, y
            (closing axis) and z (approach) axes in world coordinates.
        width: opening before closing, metres.
    """

    position: np.ndarray
    rotation: np.ndarray
    width: float

    @property
    def approach(self) -> np.ndarray:
        return self.rotation[:, 2]

    @property
    def closing_axis(self) -> np.ndarray:
        return self.rotation[:, 1]

    def matrix(self) -> np.ndarray:
        """4x4 homogeneous hand pose."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.position
        return m


def hand_rotation(approach: np.ndarray, closing_axis: np.ndarray) -> np.ndarray:
    """Rotation whose z is ``approach`` and y is ``closing_axis`` made orthogonal to it."""
    z = np.asarray(approach, dtype=float)
    z = z / np.linalg.norm(z)
    y = np.asarray(closing_axis, dtype=float)
    y = y - np.dot(y, z) * z
    n = np.linalg.norm(y)
    if n < 1e-9:
        raise ValueError("closing axis must not be parallel to the approach direction")
    y /= n
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=1)


def reference_closing_axis(approach: np.ndarray) -> np.ndarray:
    """The closing axis at yaw 0 for an approach: world x (or y) projected off it."""
    z = np.asarray(approach, dtype=float)
    z = z / np.linalg.norm(z)
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = ref - np.dot(ref, z) * z
    return y / np.linalg.norm(y)


def pose_from_approach_yaw(
    position: np.ndarray, approach: np.ndarray, yaw: float, width: float
) -> GraspPose:
    """A grasp from a TCP position, an approach direction and a yaw about it."""
    z = np.asarray(approach, dtype=float) / np.linalg.norm(approach)
    y0 = reference_closing_axis(z)
    x0 = np.cross(y0, z)
    y = np.cos(yaw) * y0 - np.sin(yaw) * x0
    return GraspPose(np.asarray(position, dtype=float), hand_rotation(z, y), float(width))


def yaw_of(rotation: np.ndarray) -> float:
    """Inverse of :func:`pose_from_approach_yaw` for the yaw angle."""
    z, y = rotation[:, 2], rotation[:, 1]
    y0 = reference_closing_axis(z)
    x0 = np.cross(y0, z)
    return float(np.arctan2(-np.dot(y, x0), np.dot(y, y0)))
