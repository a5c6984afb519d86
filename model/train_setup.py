"""What a training run builds before its first step: the model, its start and its optimiser groups.

:func:`model_config` (the checkpoint's model config), :func:`build_runtime`
(the model, seeded, from scratch, from a ROPS segmenter or a trained
3D-ADLLM), :func:`set_prior` (mask logits start at the region prior) and
:func:`param_groups` (learning-rate factors per part).
"""

from __future__ import annotations

import json

import numpy as np
import torch

from affsim.model.checkpoint import build_model, load_checkpoint, load_weights, read_info
from affsim.model.data import evenly_spaced
from affsim.model.runtime import TEXT_KINDS, ModelRuntime
from affsim.model.state import load_parts_state_dict
from affsim.model.train_config import TrainConfig


def model_config(cfg: TrainConfig) -> dict:
    """The model config (checkpoint ``model_config``) a run trains."""
    seg = {"backbone": cfg.backbone_name, "backbone_overrides": dict(cfg.backbone_overrides)}
    if cfg.kind in ("rops", "adllm"):
        seg.update(logit_bias=True, dense_head=cfg.dense_weight > 0, direct=True)
    if cfg.kind == "rops":
        return seg
    if cfg.kind == "adllm":
        return {
            "system_prompt": cfg.system_prompt,
            "affordance_head": cfg.affordance_weight > 0,
            "label_route": cfg.label_route,
            "aff_norm": True,
            "point_token_norm": True,
            "llm": {
                "backend": cfg.llm,
                "num_layers": cfg.llm_layers or None,
                "lora_rank": cfg.lora_rank,
                "lora_alpha": cfg.lora_alpha,
                "seed": cfg.seed,
            },
            "point_encoder": {
                "num_groups": cfg.point_groups,
                "group_size": cfg.point_group_size,
                "dim": cfg.point_encoder_dim,
                "depth": cfg.point_encoder_depth,
            },
            "segmenter": seg,
        }
    return {"kind": cfg.kind, **seg}


def build_runtime(cfg: TrainConfig, device: torch.device) -> ModelRuntime:
    """The model ``cfg`` trains, on ``device``: seeded weights, or those of ``init_from``."""
    encoder = None
    if cfg.kind in TEXT_KINDS:
        from affsim.model.text_encoder import TextEncoder

        encoder = TextEncoder().to(device)
    torch.manual_seed(cfg.seed)  # initial weights are a function of the seed
    model = build_model(cfg.kind, model_config(cfg), device=device)
    if cfg.kind in ("openad", "closed_set") and hasattr(model, "class_features"):
        from affsim.model.baselines import CLASS_TEXTS

        model.class_features.copy_(
            torch.nn.functional.normalize(encoder.encode(list(CLASS_TEXTS)), dim=-1)
        )
    if cfg.kind == "adllm" and cfg.init_from:
        info = read_info(cfg.init_from)
        if info.kind == "adllm":
            # A warm start: every trained weight of a 3D-ADLLM of this configuration.
            if _json(info.model_config) != _json(model_config(cfg)):
                raise ValueError(
                    f"init_from {cfg.init_from} is a 3D-ADLLM of another configuration "
                    f"({info.model_config}); this run builds {model_config(cfg)}"
                )
            load_weights(model, cfg.init_from)
            if cfg.freeze_backbone:
                model.segmenter.freeze_backbone()
            return ModelRuntime(cfg.kind, model, encoder)
        if info.kind != "rops":
            raise ValueError(
                f"init_from {cfg.init_from} is a {info.kind} checkpoint, not a ROPS or 3D-ADLLM one"
            )
        from affsim.model.rops import SegmenterConfig

        def seg(d: dict) -> SegmenterConfig:  # JSON first: lists and tuples alike
            return SegmenterConfig.from_dict(json.loads(json.dumps(d)))

        if seg(info.model_config) != seg(model_config(cfg)["segmenter"]):
            raise ValueError(
                f"the ROPS checkpoint's segmenter {info.model_config} differs from this run's "
                f"{model_config(cfg)['segmenter']}"
            )
        rops, _ = load_checkpoint(cfg.init_from, device=device)
        state = {k: v for k, v in rops.state_dict().items() if k.startswith("segmenter.")}
        load_parts_state_dict(
            {"segmenter": model.segmenter}, state, what=f"ROPS checkpoint {cfg.init_from}"
        )
    if cfg.kind == "adllm" and cfg.freeze_backbone:
        model.segmenter.freeze_backbone()
    return ModelRuntime(cfg.kind, model, encoder)


def warm_start(cfg: TrainConfig) -> bool:
    """Whether the run starts from a trained 3D-ADLLM (whose logit bias is kept)."""
    return bool(cfg.kind == "adllm" and cfg.init_from and read_info(cfg.init_from).kind == "adllm")


def _json(d: dict) -> str:
    """A config as canonical JSON (lists and tuples alike)."""
    return json.dumps(d, sort_keys=True)


def region_share(dataset, k: int = 512) -> float:
    """Mean share of points inside the asked region (or part) over ``k`` items."""
    idx = evenly_spaced(len(dataset), k)
    shares = [float(np.mean(dataset[i].mask)) for i in idx]
    return float(np.clip(np.mean(shares), 1e-3, 1 - 1e-3))


def set_prior(runtime: ModelRuntime, share: float) -> None:
    """Start the mask logits at the region prior (model.decoder), where there is a bias."""
    seg = getattr(runtime.model, "segmenter", None)
    if seg is not None and seg.decoder.cfg.logit_bias:
        seg.decoder.set_prior(share)


def param_groups(runtime: ModelRuntime, cfg: TrainConfig) -> list[dict]:
    """Optimiser groups: LoRA/<AFF> rows and the point backbone may take their own
    learning-rate factors (adllm); every other trained weight takes ``lr``.  A
    ``dense_only`` run optimises the backbone and its dense head alone."""
    m = runtime.model
    if cfg.dense_only:
        seg = m.segmenter
        dense = list(seg.backbone.parameters()) + list(seg.dense.parameters())
        return [{"params": dense, "lr": cfg.lr, "name": "backbone"}]
    params = _trainable(runtime)
    if cfg.kind != "adllm":
        return [{"params": params, "lr": cfg.lr, "name": "all"}]
    llm_ids = {id(p) for p in m.bundle.parameters_to_train()}
    backbone_ids = {id(p) for p in m.segmenter.backbone.parameters()}
    groups = {"llm": [], "backbone": [], "rest": []}
    for p in params:
        if not p.requires_grad:
            continue
        key = "llm" if id(p) in llm_ids else "backbone" if id(p) in backbone_ids else "rest"
        groups[key].append(p)
    scale = {"llm": cfg.llm_lr_scale, "backbone": cfg.backbone_lr_scale, "rest": 1.0}
    return [{"params": ps, "lr": cfg.lr * scale[k], "name": k} for k, ps in groups.items() if ps]


def _trainable(runtime: ModelRuntime) -> list[torch.nn.Parameter]:
    m = runtime.model
    if hasattr(m, "parameters_to_train"):
        return list(m.parameters_to_train())
    return [p for p in m.parameters() if p.requires_grad]
