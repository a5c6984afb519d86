"""The settings of one training run (``affsim train``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from affsim.model.llm import SYSTEM_PROMPT
from affsim.model.losses import MASK_LOSSES

STAGES = ("rops", "iras")
MODELS = ("adllm", "openad", "closed_set")


@dataclass(frozen=True)
class TrainConfig:
    """One training run.  Stage "rops" trains the ROPS model (backbone + decoder);
    stage "iras" trains ``model`` on instruction items."""

    data: str  # dataset folder (affsim dataset build)
    out: str  # run folder: checkpoint/, metrics.jsonl, plots
    stage: str = "iras"  # "rops" (3D-ADLLM stage 1) or "iras"
    model: str = "adllm"  # "adllm", "openad" or "closed_set" (IRAS stage)
    # adllm IRAS: a ROPS checkpoint (the segmenter starts from it), or a trained
    # 3D-ADLLM of the same configuration (every trained weight: a warm start)
    init_from: str | None = None
    no_rops: bool = False  # ablation: IRAS from scratch (init_from must then be None)
    steps: int = 2000  # optimiser steps
    batch_size: int = 8  # items per step; clouds per step when prompts_per_cloud > 1
    # Items (parts for ROPS, affordances for IRAS) asked of one cloud in a step:
    # the backbone runs once per cloud, the decoder once per item, so ROPS gets
    # several masks' supervision per backbone pass.  1: one item per cloud.
    prompts_per_cloud: int = 1
    lr: float = 3e-4  # peak learning rate (AdamW)
    weight_decay: float = 0.0
    warmup_steps: int = 100  # linear warm-up, then cosine decay to 0
    grad_clip: float = 1.0  # max global gradient norm
    views: tuple[str, ...] = ("full", "partial")  # training views
    points: int = 1024  # points per training cloud, a random subset (0: all); the
    # predictor runs the model at this resolution too (FPS, then nearest neighbour)
    style: str = "both"  # instruction style: reasoning, template or both
    categories: tuple[str, ...] = ()  # train (and validate) on these categories only; () = all
    mask_loss: str = "bce+dice"  # "bce+dice", or "bce" / "dice" alone (ablations)
    unbalanced: bool = True  # weigh samples by the per-affordance factor
    text_weight: float = 1.0  # weight of the answer cross-entropy
    affordance_weight: float = 0.5  # adllm: the <AFF> affordance classifier's CE (0: no head)
    dense_weight: float = 1.0  # rops/adllm: the dense label head's BCE + Dice (0: no head)
    # rops/adllm: extra clouds per step that train only the point backbone and
    # its dense label head (no LLM, no decoder): the segmenter was underfit
    # (train and test IoU alike) while an IRAS step spends 55% of its time in
    # the LLM, so these buy backbone supervision at a fraction of a full item.
    dense_clouds: int = 0
    # rops/adllm: train only the point backbone and its dense label head, on
    # dense_clouds clouds per step; every other weight (LLM, LoRA, decoder,
    # heads) stays as init_from left it.  Why: the released 2-hour recipe's
    # backbone, trained with every loss at once, gave the asked affordance's
    # dense map 56.4 val mIoU^i (the routing picked the right map for 98% of
    # questions, so this capped the mask); 12 minutes of dense-only steps (one
    # thread, 16 clouds a step) reached 62.1 from random weights and 67.8 from
    # that backbone.
    dense_only: bool = False
    label_route: bool = True  # adllm: weigh the dense label maps by the affordance head
    llm_lr_scale: float = 1.0  # adllm: lr factor of LoRA and the <AFF> rows
    backbone_lr_scale: float = 1.0  # adllm: lr factor of the ROPS-initialised point backbone
    freeze_backbone: bool = False  # adllm IRAS: keep the ROPS backbone fixed (cheaper steps)
    prior_init: bool = True  # start the mask logits at the training data's region share
    augment: bool = True  # rotation, scale, jitter and density (model.augment)
    free_rotation: float = 0.25  # share of training clouds turned by a random 3D rotation
    seed: int = 0  # initialisation, data order, dropout
    eval_every: int = 200  # steps between validations (0: only at the end)
    val_items: int = 128  # validation items (evenly spaced over the val split)
    save_every: int = 200  # steps between checkpoints
    log_every: int = 10  # steps between metric log lines
    device: str = "cpu"
    threads: int = 0  # torch threads (0: torch's default)
    # model shape (adllm; backbone also for the baselines)
    llm: str = "smollm2"  # "smollm2", "tiny", or a local Hugging Face folder
    llm_layers: int = 0  # keep only the first K LLM layers (0: all)
    system_prompt: str | None = SYSTEM_PROMPT  # the chat's system message; None: the template's
    lora_rank: int = 8
    lora_alpha: int = 16
    point_groups: int = 64  # point tokens of the point encoder (+1 CLS)
    point_group_size: int = 32
    point_encoder_dim: int = 256
    point_encoder_depth: int = 4
    backbone: str = ""  # "" = point_transformer for adllm/rops, dgcnn for baselines
    backbone_overrides: dict = field(default_factory=dict)  # fields of the backbone's config

    def __post_init__(self) -> None:
        if self.stage not in STAGES:
            raise ValueError(f"stage must be one of {STAGES}, got {self.stage!r}")
        if self.model not in MODELS:
            raise ValueError(f"model must be one of {MODELS}, got {self.model!r}")
        if self.stage == "rops" and self.model != "adllm":
            raise ValueError(f"the ROPS stage belongs to adllm; got model {self.model!r}")
        if self.mask_loss not in MASK_LOSSES:
            raise ValueError(f"mask_loss must be one of {MASK_LOSSES}, got {self.mask_loss!r}")
        if self.no_rops and self.init_from:
            raise ValueError("no_rops (the ablation) and init_from exclude each other")
        if self.stage == "iras" and self.model == "adllm" and not (self.no_rops or self.init_from):
            raise ValueError(
                "the adllm IRAS stage starts from a ROPS checkpoint: pass init_from "
                "(train one with --stage rops) or no_rops=True for the ablation"
            )
        for name in (
            "steps",
            "batch_size",
            "save_every",
            "log_every",
            "val_items",
            "prompts_per_cloud",
        ):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        for name in ("llm_lr_scale", "backbone_lr_scale"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.dense_weight < 0:
            raise ValueError(f"dense_weight must be >= 0, got {self.dense_weight}")
        if self.dense_clouds < 0:
            raise ValueError(f"dense_clouds must be >= 0, got {self.dense_clouds}")
        if self.dense_clouds and (self.dense_weight <= 0 or self.kind not in ("rops", "adllm")):
            raise ValueError(
                "dense_clouds trains the dense label head of ROPS and 3D-ADLLM: it needs "
                f"dense_weight > 0 and model adllm (got dense_weight {self.dense_weight}, "
                f"model {self.model!r})"
            )
        if self.dense_only and not self.dense_clouds:
            raise ValueError(
                "dense_only trains on the dense_clouds clouds of each step: pass --dense-clouds K"
            )
        if self.dense_only and self.freeze_backbone:
            raise ValueError(
                "dense_only trains the backbone; it cannot be frozen (freeze_backbone)"
            )
        if self.label_route and (self.affordance_weight <= 0 or self.dense_weight <= 0):
            raise ValueError(
                "label_route needs affordance_weight > 0 and dense_weight > 0 "
                "(pass --no-label-route for the paper's model without them)"
            )
        if self.affordance_weight < 0 or not 0.0 <= self.free_rotation <= 1.0:
            raise ValueError(
                f"affordance_weight must be >= 0 and free_rotation in [0, 1], got "
                f"{self.affordance_weight}, {self.free_rotation}"
            )
        if self.lr <= 0 or self.grad_clip <= 0:
            raise ValueError(f"lr and grad_clip must be > 0, got {self.lr}, {self.grad_clip}")
        if self.warmup_steps < 0 or self.eval_every < 0 or self.llm_layers < 0:
            raise ValueError("warmup_steps, eval_every and llm_layers must be >= 0")
        object.__setattr__(self, "views", tuple(self.views))
        object.__setattr__(self, "categories", tuple(self.categories))

    @property
    def kind(self) -> str:
        """The checkpoint kind this run produces."""
        return "rops" if self.stage == "rops" else self.model

    @property
    def backbone_name(self) -> str:
        if self.backbone:
            return self.backbone
        return "point_transformer" if self.model == "adllm" else "dgcnn"

    def to_dict(self) -> dict:
        return asdict(self)
