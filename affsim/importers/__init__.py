"""Mesh importers: real meshes with affordance labels -> LabeledObject.

* :func:`load_labeled_mesh`: any mesh file plus a JSON/npz label sidecar
  (formats in :mod:`affsim.importers.mesh`).
* :func:`load_partnet_folder`: a PartNet shape folder, labelled through
  :data:`PARTNET_AFFORDANCES`.
* :func:`load_transferred`: a mesh labelled from a labelled point cloud of the
  same shape (3D AffordanceNet), refused when they do not match.

Every importer repairs the mesh, converts it to metres, z up, resting on
z = 0, and cuts each part into convex pieces with CoACD, cached on disk
(:mod:`affsim.importers.coacd_cache`).
"""

from __future__ import annotations

from affsim.importers.coacd_cache import CoacdConfig, convex_pieces
from affsim.importers.mesh import load_labeled_mesh
from affsim.importers.partnet import PARTNET_AFFORDANCES, load_partnet_folder, partnet_parts
from affsim.importers.transfer import TransferConfig, load_transferred, transfer_labels

__all__ = [
    "PARTNET_AFFORDANCES",
    "CoacdConfig",
    "TransferConfig",
    "convex_pieces",
    "load_labeled_mesh",
    "load_partnet_folder",
    "load_transferred",
    "partnet_parts",
    "transfer_labels",
]
