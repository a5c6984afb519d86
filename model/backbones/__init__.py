"""Pure-torch point networks: neighbourhood ops, the Point-BERT token encoder, dense backbones.

Dense backbones map ``(xyz (B, N, 3), feats (B, N, C_in) | None) -> (B, N, out_dim)``
and expose ``.out_dim``; build one by name with `build_backbone`:

    >>> net = build_backbone("dgcnn", k=8, out_dim=32)
    >>> net.out_dim
    32

Overrides are fields of the backbone's config dataclass; lists (as from JSON)
are turned into tuples.  No module here draws from a global RNG except
torch's default parameter init, which the caller seeds.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from torch import nn

from affsim.model.backbones.dgcnn import Dgcnn, DgcnnConfig
from affsim.model.backbones.ops import farthest_point_sample, gather, interpolate, knn
from affsim.model.backbones.point_bert import PointBertConfig, PointBertEncoder
from affsim.model.backbones.point_transformer import PointTransformer, PointTransformerConfig
from affsim.model.backbones.pointnet2 import PointNet2, PointNet2Config


@dataclass(frozen=True)
class BackboneSpec:
    """A registered dense backbone: its config dataclass and the module built from one."""

    config: type
    model: type[nn.Module]


BACKBONES: dict[str, BackboneSpec] = {
    "point_transformer": BackboneSpec(PointTransformerConfig, PointTransformer),
    "pointnet2": BackboneSpec(PointNet2Config, PointNet2),
    "dgcnn": BackboneSpec(DgcnnConfig, Dgcnn),
}


def _tuples(value: Any) -> Any:
    """Lists (JSON's arrays) to tuples, recursively: the configs are frozen and hashable."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list | tuple) else value


def build_backbone(name: str, **overrides: Any) -> nn.Module:
    """A dense backbone by registry name, its config's fields overridden.

    Args:
        name: a key of `BACKBONES`.
        **overrides: fields of that backbone's config (e.g. ``out_dim=64``).

    Returns:
        The module, with torch's default (caller-seeded) initialisation.

    Raises:
        ValueError: for an unknown name or config field, listing the valid ones.
    """
    if name not in BACKBONES:
        raise ValueError(f"unknown backbone {name!r}; valid: {sorted(BACKBONES)}")
    spec = BACKBONES[name]
    fields = [f.name for f in dataclasses.fields(spec.config)]
    unknown = sorted(set(overrides) - set(fields))
    if unknown:
        raise ValueError(f"unknown {name} config fields {unknown}; valid: {fields}")
    return spec.model(spec.config(**{k: _tuples(v) for k, v in overrides.items()}))


__all__ = [
    "BACKBONES",
    "BackboneSpec",
    "Dgcnn",
    "DgcnnConfig",
    "PointBertConfig",
    "PointBertEncoder",
    "PointNet2",
    "PointNet2Config",
    "PointTransformer",
    "PointTransformerConfig",
    "build_backbone",
    "farthest_point_sample",
    "gather",
    "interpolate",
    "knn",
]
