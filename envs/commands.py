"""``affsim`` subcommands that live in envs (``eval-policy``).

affsim must not import envs, so its CLI finds these through the
``affsim.commands`` entry-point group (pyproject.toml): each entry point is a
function that adds one subparser and sets its ``handler(args) -> str``.
This module only defines arguments; the work is imported when the command runs.
"""

from __future__ import annotations

import argparse
import sys

POLICIES = ("random", "oracle", "predictor")


def add_eval_policy(sub: argparse._SubParsersAction) -> None:
    """Add ``eval-policy`` to the ``affsim`` command's subparsers."""
    p = sub.add_parser("eval-policy", help="success rate of a policy on an affsim env")
    p.add_argument("--env", default="affsim/Grasp-v0", help="affsim/Grasp-v0 or affsim/Touch-v0")
    p.add_argument(
        "--policy",
        default=None,
        choices=POLICIES,
        help="default: predictor when --predictor is given, else oracle",
    )
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--split", default="test", help="object split: train, val or test")
    p.add_argument("--seed", type=int, default=0, help="episode i is reset(seed=SEED + i)")
    p.add_argument("--workers", type=int, default=1, help="> 1: an AsyncVectorEnv")
    p.add_argument("--categories", default="", help="comma list (default: all the task has)")
    p.add_argument("--instruction-split", default=None, help="train, closed, paraphrase or open")
    p.add_argument("--env-kwargs", default="{}", help="JSON object of further env kwargs")
    p.add_argument(
        "--predictor",
        default=None,
        help="MODULE:FACTORY or PATH.py:FACTORY (e.g. ./mypred.py:Factory; MODULE is looked "
        "up on sys.path, then in the current directory) returning a Predictor, or an informed "
        "reference told the true category and affordance (affsim.benchmarks.references:whole_object, "
        ":category_prior); implies --policy predictor",
    )
    p.add_argument(
        "--predictor-kwargs", default="{}", help="JSON object of the factory's keyword arguments"
    )
    p.add_argument(
        "-o",
        "--out",
        default=None,
        help="JSON path (default: reports/eval/...); records stream to the .jsonl beside it",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the records in OUT.jsonl of a stopped run with the same arguments",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(handler=_eval_policy)


def _eval_policy(args: argparse.Namespace) -> str:
    from affsim.envs.evaluate import config_from_args, main_from_args

    try:
        return main_from_args(args)
    except KeyboardInterrupt:
        jsonl = config_from_args(args).records_path
        print(
            f"\naffsim eval-policy: stopped; the finished episodes are in {jsonl}; run the same "
            "command with --resume to continue",
            file=sys.stderr,
        )
        raise SystemExit(130) from None
