"""Geometry primitives that come with their own convex decomposition.

Every builder returns a :class:`Shape`: a visual surface (``trimesh.Trimesh``,
outward normals, not necessarily watertight) and a tuple of convex pieces whose
union approximates the solid the surface bounds.  Procedural objects are made
only from these, so MuJoCo never needs CoACD for them.

Conventions: metres, right-handed, z up.  Points are ``(k, 3)`` float64 arrays.
Profiles for solids of revolution are ``(k, 2)`` arrays of ``(r, z)``.

Approximation error, by construction (stated here, checked in the tests):
revolved pieces are hulls of polygonal wedges, so with ``W`` wedges a curved
wall of radius ``r`` is followed within ``r * (1 - cos(pi / W))`` (0.5% of r at
W = 32); swept tubes within the same bound for their ring count.

This module is the public home of the geometry API (object families use it as
``from affsim.objects import geometry as g``); the code lives in:

* :mod:`affsim.objects.shape`: :class:`Shape`, :func:`union` and the transforms;
* :mod:`affsim.objects.solids`: convex primitives (hull, boxes, cylinder, ...);
* :mod:`affsim.objects.revolution`: lathed solids and vessel shells;
* :mod:`affsim.objects.sweeps`: tubes and lofts;
* :mod:`affsim.objects.outlines`: arcs, paths and 2-D outlines.
"""

from __future__ import annotations

from affsim.objects.outlines import arc, resample_path, rounded_rect, superellipse
from affsim.objects.revolution import (
    auto_wedges,
    curvature_bands,
    lathe_shell,
    lathe_solid,
    offset_profile,
)
from affsim.objects.shape import (
    DEFAULT_SECTIONS,
    ArrayLike,
    Shape,
    frame_from_z,
    rotation,
    translation,
    union,
)
from affsim.objects.solids import (
    box,
    box_between,
    capsule,
    convex_mesh,
    cylinder,
    ellipsoid,
    hollow_box,
    hull,
    open_front_liner,
    prism,
)
from affsim.objects.sweeps import loft, tube

__all__ = [
    "DEFAULT_SECTIONS",
    "ArrayLike",
    "Shape",
    "arc",
    "auto_wedges",
    "box",
    "box_between",
    "capsule",
    "convex_mesh",
    "curvature_bands",
    "cylinder",
    "ellipsoid",
    "frame_from_z",
    "hollow_box",
    "hull",
    "lathe_shell",
    "lathe_solid",
    "loft",
    "offset_profile",
    "open_front_liner",
    "prism",
    "resample_path",
    "rotation",
    "rounded_rect",
    "superellipse",
    "translation",
    "tube",
    "union",
]
