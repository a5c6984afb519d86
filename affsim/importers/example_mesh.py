"""A kettle-like mesh with a per-face label sidecar, made from primitives (nothing downloaded).

The worked example of bringing your own object (``examples/bring_your_own_object.py``)
and the importer's tests use it: a closed cylindrical body, a spout and a
side handle of three bars, in one mesh, with a JSON sidecar that labels each
face.  Every piece is convex and closed, so an import needs no CoACD run.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh

from affsim.io import write_text

# m: body radius and height, the handle's bar (x, y, z size), its reach from the body.
BODY_RADIUS = 0.075
BODY_HEIGHT = 0.16
HANDLE_BAR = (0.016, 0.022, 0.1)
HANDLE_GAP = 0.03  # m between the body's wall and the bar: room for a finger
PARTS = {  # part -> affordances
    "body": ("contain", "wrap_grasp"),
    "spout": ("pour",),
    "handle": ("grasp",),
}


def _box(extents, centre) -> trimesh.Trimesh:
    return trimesh.creation.box(
        extents=extents, transform=trimesh.transformations.translation_matrix(centre)
    )


def kettle_pieces() -> dict[str, list[trimesh.Trimesh]]:
    """The kettle's closed convex pieces by part, metres, z up, resting on z = 0."""
    body = trimesh.creation.cylinder(radius=BODY_RADIUS, height=BODY_HEIGHT, sections=32)
    body.apply_translation([0.0, 0.0, BODY_HEIGHT / 2])
    spout = trimesh.creation.cylinder(radius=0.012, height=0.09, sections=12)
    tilt = trimesh.transformations.rotation_matrix(np.radians(-50.0), [0, 1, 0])
    spout.apply_transform(tilt)
    # Its inner end 3 mm into the wall: joined, with little of it hidden inside.
    spout.apply_translation([-BODY_RADIUS + 0.003 - 0.045 * np.sin(np.radians(50.0)), 0.0, 0.11])
    bx, by, bz = HANDLE_BAR
    x_bar = BODY_RADIUS + HANDLE_GAP + bx / 2
    z_mid = 0.085
    bar = _box([bx, by, bz], [x_bar, 0.0, z_mid])
    # Stubs from inside the wall to the bar, at the bar's two ends.
    x0, x1 = BODY_RADIUS - 0.002, x_bar - bx / 2 + 0.002
    stubs = [
        # Thinner than the bar: their buried ends (hidden from sampling) stay small.
        _box([x1 - x0, 0.014, 0.012], [(x0 + x1) / 2, 0.0, z_mid + s * (bz / 2 - 0.006)])
        for s in (-1.0, 1.0)
    ]
    return {"body": [body], "spout": [spout], "handle": [bar, *stubs]}


def kettle_mesh() -> tuple[trimesh.Trimesh, dict]:
    """The kettle as one mesh and its per-face sidecar (format ``affsim-labels-v1``)."""
    pieces = kettle_pieces()
    meshes, parts, start = [], [], 0
    for name, group in pieces.items():
        n = sum(len(m.faces) for m in group)
        parts.append(
            {"name": name, "affordances": list(PARTS[name]), "faces": list(range(start, start + n))}
        )
        meshes += group
        start += n
    mesh = trimesh.util.concatenate(meshes)
    doc = {"format": "affsim-labels-v1", "level": "face", "count": len(mesh.faces), "parts": parts}
    return mesh, doc


def write_kettle(folder: str | Path, *, mass: float | None = None) -> tuple[Path, Path]:
    """Write ``kettle.obj`` and ``kettle.labels.json`` into ``folder``.

    Args:
        folder: where to write (made if missing).
        mass: kg, written into the sidecar as the object's total; None: none.

    Returns:
        (mesh path, sidecar path).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    mesh, doc = kettle_mesh()
    if mass is not None:
        doc["mass"] = mass
    mesh_path, labels_path = folder / "kettle.obj", folder / "kettle.labels.json"
    write_text(mesh_path, trimesh.exchange.obj.export_obj(mesh, include_normals=False))
    write_text(labels_path, json.dumps(doc))
    return mesh_path, labels_path
