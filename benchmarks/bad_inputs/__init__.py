"""Bad inputs: every malformed or hostile input tried, each in its own interpreter with a timeout.

Run: ``python -m affsim.benchmarks.bad_inputs [--timeout 60] [--only GROUP]``.

Groups: env actions, env kwargs, reset options; meshes and label sidecars of
the importer; 3D AffordanceNet pickles; checkpoints; dataset folders; CLI
arguments.  Every case runs in a child process (``--case NAME``), so a hang
(past the timeout) or an interpreter crash (a signal, a non-zero exit without
a result) is caught and counted, never taken for a pass.

Outcomes:

* **clear error**: an exception of a user-facing type (ValueError, TypeError,
  an OSError, ImportError, an unpickling or Gymnasium error) whose message
  matches what the case expects it to name (the field, the file, the option);
  for the CLI: a non-zero exit, no traceback, an ``error`` line on stderr.
* **correct behaviour**: the input is valid after all (an out-of-range action
  is clipped, as documented) and the case's check of the result passed.
* **unclear error**: an exception, but an internal one (KeyError,
  AttributeError, IndexError, ...) or one that does not name the problem.
* **traceback** (CLI): the command printed a Python traceback.
* **silent wrong result**: it returned normally and the result is wrong (or
  a bad input was accepted without a word).
* **hang**: no result within the timeout.  **crash**: the interpreter died.

Bar: 100% clear error or correct behaviour.

The package: ``base`` (the registry: ``Case``, ``CASES``, the outcome and
group names), one module per group (``env_actions``, ``env_kwargs``,
``reset_options``, ``meshes``, ``pickles``, ``checkpoints``,
``dataset_folders``, ``cli_arguments``), ``fixtures`` (the tiny dataset and
checkpoint), ``runner`` (a case in a child interpreter, classified),
``report`` and ``cli`` (the arguments).  Importing the package adds every
group's cases to ``CASES``, in ``GROUPS`` order: the child finds its case
there by name (``python -m affsim.benchmarks.bad_inputs --case NAME``).
"""

from __future__ import annotations

from affsim.benchmarks.bad_inputs import (
    checkpoints,
    cli_arguments,
    dataset_folders,
    env_actions,
    env_kwargs,
    meshes,
    pickles,
    reset_options,
)
from affsim.benchmarks.bad_inputs.base import (
    CASES,
    GROUPS,
    OUTCOMES,
    PASS,
    Case,
    add_case,
    case,
    must_raise,
)
from affsim.benchmarks.bad_inputs.cli import main
from affsim.benchmarks.bad_inputs.fixtures import prepare_fixtures
from affsim.benchmarks.bad_inputs.report import report_body
from affsim.benchmarks.bad_inputs.runner import Result, classify, run, run_case, run_child

# Each group's module adds its cases, in GROUPS order: the order they run and are listed in.
_ADD_CASES = {
    "env actions": env_actions.add_cases,
    "env kwargs": env_kwargs.add_cases,
    "reset options": reset_options.add_cases,
    "meshes and sidecars": meshes.add_cases,
    "pickles": pickles.add_cases,
    "checkpoints": checkpoints.add_cases,
    "dataset folders": dataset_folders.add_cases,
    "CLI arguments": cli_arguments.add_cases,
}
for _group in GROUPS:
    _ADD_CASES[_group]()

__all__ = [
    "CASES",
    "GROUPS",
    "OUTCOMES",
    "PASS",
    "Case",
    "Result",
    "add_case",
    "case",
    "classify",
    "main",
    "must_raise",
    "prepare_fixtures",
    "report_body",
    "run",
    "run_case",
    "run_child",
]
