"""``affsim`` subcommands that live in envs (``eval-policy``).

affsim must not import envs, so its CLI finds these through the
``affsim.commands`` entry-point group (pyproject.toml): each entry point is a
function that adds one subparser and sets its ``handler(args) -> str``.
This module only defines arguments (the names it offers come from their
owners: the ids from :mod:`affsim.envs.registration`, the policies from
:mod:`affsim.envs.policies`); the work is imported when the command runs.
"""

from __future__ import annotations

import argparse
import sys

from affsim.envs.policies import POLICIES
from affsim.envs.registration import ENV_IDS, ONE_STEP_ENV_IDS

INSTRUCTION_SPLIT_HELP = (
    "questions: train, closed, paraphrase or open (default: closed, the held-out "
    "questions of 3D-AffordanceLLM; train with --split train)"
)


def add_eval_policy(sub: argparse._SubParsersAction) -> None:
    """Add ``eval-policy`` to the ``affsim`` command's subparsers."""
    p = sub.add_parser(
        "eval-policy",
        help="success rate of a policy on an affsim env",
        description="Runs episodes of a one-step policy (random, oracle, or the planner driven "
        "by a predictor) and writes the summary JSON and its records (.jsonl).",
    )
    p.add_argument(
        "--env",
        default="affsim/Grasp-v1",
        help=f"registered env id: {', '.join(ENV_IDS)} (eval-policy runs {' and '.join(ONE_STEP_ENV_IDS)}"
        "; -v1 redraws episodes whose asked region the view hides, -v0 keeps them; "
        "GraspControl is the step-by-step control env for RL agents: "
        "python -m affsim.benchmarks.rl)",
    )
    p.add_argument(
        "--policy",
        default=None,
        choices=POLICIES,
        help="default: predictor when --predictor is given, else oracle",
    )
    p.add_argument("--episodes", type=int, default=100, help="episodes to run")
    p.add_argument("--split", default="test", help="object split: train, val or test")
    p.add_argument("--seed", type=int, default=0, help="episode i is reset(seed=SEED + i)")
    p.add_argument(
        "--workers", type=int, default=1, help="> 1: an AsyncVectorEnv (local) or Ray CPUs (ray)"
    )
    p.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local: this process or an AsyncVectorEnv; ray: seeded chunks of episodes as Ray "
        "tasks (the .[ray] extra); the same records either way",
    )
    p.add_argument(
        "--address",
        default=None,
        help="with --backend ray: a running cluster ('auto', 'ray://HOST:PORT'); default: start "
        "a local Ray with --workers CPUs",
    )
    p.add_argument("--categories", default="", help="comma list (default: all the task has)")
    p.add_argument("--instruction-split", default=None, help=INSTRUCTION_SPLIT_HELP)
    p.add_argument(
        "--env-kwargs",
        default="{}",
        help="JSON object of further env kwargs, e.g. '{\"n_points\": 1024}'",
    )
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
        help="JSON path (default: reports/eval/ENV_POLICY_SPLIT_seedSEED.json, POLICY being the "
        "policy or predictor-NAME); records stream to the .jsonl beside it",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the records in OUT.jsonl of a stopped run with the same arguments",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an existing OUT and its .jsonl (without it or --resume, an existing OUT "
        "is an error)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(handler=_eval_policy)


def _eval_policy(args: argparse.Namespace) -> str:
    from affsim.envs.evaluate import WorkerDied, config_from_args, main_from_args

    try:
        return main_from_args(args)
    except WorkerDied as err:  # not a bad argument: the message says how to go on
        print(f"affsim eval-policy: {err}", file=sys.stderr)
        raise SystemExit(1) from None
    except KeyboardInterrupt:
        jsonl = config_from_args(args).records_path
        print(
            f"\naffsim eval-policy: stopped; the finished episodes are in {jsonl}; run the same "
            "command with --resume to continue",
            file=sys.stderr,
        )
        raise SystemExit(130) from None
