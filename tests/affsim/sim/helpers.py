"""Helpers of the simulation tests: a two-part box, a handle grasp."""

from __future__ import annotations

import numpy as np

from affsim.objects import LabeledObject, Part
from affsim.objects import geometry as g
from affsim.sim.grasp_pose import GraspPose, hand_rotation
from affsim.sim.scene import Scene


def two_part_box() -> LabeledObject:
    """A 4 x 4 x 6 cm box: the lower half 'base' (grasp), the upper half 'lid' (open)."""
    base = g.box([0.04, 0.04, 0.03], center=[0, 0, 0.015])
    lid = g.box([0.04, 0.04, 0.03], center=[0, 0, 0.045])
    parts = (
        Part("base", base.mesh, frozenset({"grasp"}), base.pieces, "plastic"),
        Part("lid", lid.mesh, frozenset({"open"}), lid.pieces, "plastic"),
    )
    return LabeledObject("Bottle", 0, parts, {"variant": "test-box"})


def handle_grasp(scene: Scene) -> GraspPose:
    """A side grasp across the outer bar of the mug's handle (from its geometry)."""
    obj = scene.obj
    _, rot = scene.object_pose()
    handle = obj.part("handle").mesh.vertices
    body_axis = np.array([0.0, 0.0])  # the mug is centred in its frame
    radial = handle[:, :2] - body_axis
    far = handle[np.linalg.norm(radial, axis=1) > np.linalg.norm(radial, axis=1).max() - 0.012]
    centre = far.mean(axis=0)
    out = np.array([centre[0], centre[1], 0.0])
    out /= np.linalg.norm(out)
    thickness = float(obj.params["handle_thickness"])
    tcp = centre - out * thickness * 0.2
    approach = -(rot @ out)
    closing = rot @ np.cross([0.0, 0.0, 1.0], out)
    return GraspPose(scene.to_world(tcp[None])[0], hand_rotation(approach, closing), 0.05)
