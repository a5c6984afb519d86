"""``affsim`` subcommands that live in model (``eval-seg``).

affsim must not import model, so its CLI finds these through the
``affsim.commands`` entry-point group (pyproject.toml): each entry point is a
function that adds one subparser and sets its ``handler(args) -> str``.
``affsim --help`` loads every entry point, so this module imports only
argparse; the work (torch, the model) is imported when a command runs.
"""

from __future__ import annotations

import argparse

# As eval-policy's (envs.commands), which model/ must not import; a copy rather than
# an import of affsim.instructions, so that `affsim --help` loads only argparse here
# (tests/model/test_evaluation.py holds this module to that).
INSTRUCTION_SPLIT_HELP = (
    "questions: train, closed, paraphrase or open (default: closed, the held-out "
    "questions of 3D-AffordanceLLM; train with --split train)"
)


def add_eval_seg(sub: argparse._SubParsersAction) -> None:
    """Add ``eval-seg`` to the ``affsim`` command's subparsers."""
    p = sub.add_parser(
        "eval-seg",
        help="3D-AffordanceLLM segmentation metrics of a checkpoint or predictor on an IRAS split",
    )
    p.add_argument(
        "--checkpoint",
        default=None,
        help="checkpoint folder to evaluate (e.g. model/checkpoints/adllm); give it or --predictor",
    )
    p.add_argument(
        "--predictor",
        default=None,
        help="instead of --checkpoint: MODULE:FACTORY or PATH.py:FACTORY (e.g. "
        "./mypred.py:Factory) returning a Predictor",
    )
    p.add_argument(
        "--predictor-kwargs", default="{}", help="JSON object of the factory's keyword arguments"
    )
    p.add_argument("--data", required=True, help="folder of a built dataset (affsim dataset build)")
    p.add_argument("--split", default="test", help="shape split: train, val or test")
    p.add_argument("--views", default="full", help="comma list of full, partial")
    p.add_argument("--instruction-split", default=None, help=INSTRUCTION_SPLIT_HELP)
    p.add_argument("--style", default="both", help="questions: reasoning, template or both")
    p.add_argument("--threshold", type=float, default=0.5, help="mask = scores >= THRESHOLD")
    p.add_argument("--batch-size", type=int, default=8, help="items (or clouds) per step")
    p.add_argument(
        "--prompts-per-cloud",
        type=int,
        default=1,
        help="items asked of one cloud per step (ROPS: parts); the backbone runs once per cloud",
    )
    p.add_argument(
        "--max-items", type=int, default=None, help="evaluate only the first N items (default: all)"
    )
    p.add_argument("--device", default="cpu", help="torch device")
    p.add_argument(
        "-o",
        "--out",
        default=None,
        help="JSON path (default: reports/eval-seg/NAME_SPLIT.json, NAME being the checkpoint "
        "folder's or the predictor's name; non-default views, questions, style and --max-items "
        "are added)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an existing OUT (without it, an existing OUT is an error)",
    )
    p.set_defaults(handler=_eval_seg)


def _eval_seg(args: argparse.Namespace) -> str:
    from affsim.model.evaluation import main_from_args

    return main_from_args(args)


def add_train(sub: argparse._SubParsersAction) -> None:
    """Add ``train`` (ROPS pre-training, IRAS fine-tuning, baselines) to the subparsers."""
    p = sub.add_parser(
        "train",
        help="train 3D-ADLLM (--stage rops, then --stage iras --init-from) or a baseline",
        description="Flags mirror model.train_config.TrainConfig; an existing --out resumes.",
    )
    p.add_argument("--data", required=True, help="folder of a built dataset (affsim dataset build)")
    p.add_argument("--out", required=True, help="run folder (resumed if it holds a checkpoint)")
    p.add_argument("--stage", default="iras", help="rops (3D-ADLLM stage 1) or iras")
    p.add_argument("--model", default="adllm", help="adllm, openad or closed_set")
    p.add_argument(
        "--init-from",
        default=None,
        help="adllm IRAS: a ROPS checkpoint, or a 3D-ADLLM of the same configuration (warm start)",
    )
    p.add_argument("--no-rops", action="store_true", help="ablation: IRAS without ROPS")
    p.add_argument(
        "--no-unbalanced", action="store_true", help="ablation: no per-affordance factor"
    )
    p.add_argument("--mask-loss", default="bce+dice", help="bce+dice, bce or dice (ablations)")
    p.add_argument("--steps", type=int, default=2000, help="optimiser steps")
    p.add_argument("--batch-size", type=int, default=8, help="items (or clouds) per step")
    p.add_argument(
        "--prompts-per-cloud",
        type=int,
        default=1,
        help="items asked of one cloud per step (ROPS: parts); the backbone runs once per cloud",
    )
    p.add_argument("--lr", type=float, default=3e-4, help="peak learning rate (AdamW)")
    p.add_argument("--weight-decay", type=float, default=0.0, help="AdamW weight decay")
    p.add_argument(
        "--warmup-steps", type=int, default=100, help="linear warm-up steps of the learning rate"
    )
    p.add_argument("--grad-clip", type=float, default=1.0, help="clip the gradient norm to this")
    p.add_argument("--views", default="full,partial", help="comma list of full, partial")
    p.add_argument("--style", default="both", help="reasoning, template or both")
    p.add_argument("--categories", default="", help="comma list to train on (default: all)")
    p.add_argument("--points", type=int, default=1024, help="points per training cloud (0: all)")
    p.add_argument(
        "--text-weight", type=float, default=1.0, help="weight of the answer's text loss"
    )
    p.add_argument(
        "--affordance-weight",
        type=float,
        default=0.5,
        help="adllm: weight of the <AFF> affordance classifier (0: none)",
    )
    p.add_argument(
        "--dense-weight",
        type=float,
        default=1.0,
        help="rops/adllm: weight of the backbone's dense label head (0: none)",
    )
    p.add_argument(
        "--no-label-route",
        action="store_true",
        help="adllm: no label route (the paper's mask path alone)",
    )
    p.add_argument("--llm-lr-scale", type=float, default=1.0, help="adllm: lr factor of LoRA/<AFF>")
    p.add_argument(
        "--backbone-lr-scale", type=float, default=1.0, help="adllm: lr factor of the backbone"
    )
    p.add_argument(
        "--freeze-backbone", action="store_true", help="adllm IRAS: keep the ROPS backbone fixed"
    )
    p.add_argument(
        "--no-prior-init", action="store_true", help="start the mask logits at 0, not the prior"
    )
    p.add_argument(
        "--dense-clouds",
        type=int,
        default=0,
        help="rops/adllm: extra clouds per step that train only the backbone's dense label head",
    )
    p.add_argument(
        "--dense-only",
        action="store_true",
        help="rops/adllm: train only the backbone and its dense label head on the "
        "--dense-clouds clouds (everything else stays as --init-from left it)",
    )
    p.add_argument("--no-augment", action="store_true", help="no rotation/scale/jitter/density")
    p.add_argument(
        "--free-rotation",
        type=float,
        default=0.25,
        help="share of training clouds given a random 3D rotation (the rest: about z)",
    )
    p.add_argument(
        "--system-prompt",
        default=None,
        help="the chat's system message (default: 3D-ADLLM's short one; 'template': the LLM's own)",
    )
    p.add_argument(
        "--seed", type=int, default=0, help="seed of the model's initialisation and the data order"
    )
    p.add_argument("--eval-every", type=int, default=200, help="validate every N steps")
    p.add_argument("--val-items", type=int, default=128, help="validation items")
    p.add_argument("--save-every", type=int, default=200, help="save the checkpoint every N steps")
    p.add_argument("--log-every", type=int, default=10, help="log the losses every N steps")
    p.add_argument("--device", default="cpu", help="torch device")
    p.add_argument("--threads", type=int, default=0, help="torch threads (0: default)")
    p.add_argument("--llm", default="smollm2", help="smollm2, tiny, or a local HF model folder")
    p.add_argument("--llm-layers", type=int, default=0, help="keep the first K LLM layers (0: all)")
    p.add_argument("--lora-rank", type=int, default=8, help="adllm: LoRA rank")
    p.add_argument("--lora-alpha", type=int, default=16, help="adllm: LoRA alpha")
    p.add_argument("--point-groups", type=int, default=64, help="point tokens (+1 CLS)")
    p.add_argument("--point-group-size", type=int, default=32, help="points per point group")
    p.add_argument("--point-encoder-dim", type=int, default=256, help="width of the point encoder")
    p.add_argument(
        "--point-encoder-depth", type=int, default=4, help="transformer blocks of the point encoder"
    )
    p.add_argument(
        "--backbone",
        default="",
        help="point_transformer, pointnet2 or dgcnn (default: the model's own)",
    )
    p.add_argument("--backbone-overrides", default="{}", help="JSON of backbone config fields")
    p.set_defaults(handler=_train)


def _train(args: argparse.Namespace) -> str:
    from affsim.model.train import main_from_args

    return main_from_args(args)
