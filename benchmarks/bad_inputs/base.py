"""The cases' registry: outcome and group names, :class:`Case`, ``CASES`` and
the helpers each group module adds its cases with."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

PASS = ("clear error", "correct behaviour")
OUTCOMES = (
    "clear error",
    "correct behaviour",
    "unclear error",
    "traceback",
    "silent wrong result",
    "hang",
    "crash",
)
GROUPS = (
    "env actions",
    "env kwargs",
    "reset options",
    "meshes and sidecars",
    "pickles",
    "checkpoints",
    "dataset folders",
    "CLI arguments",
)
CLEAR_TYPE_NAMES = (
    "ValueError",
    "TypeError",
    "OSError",
    "ImportError",
    "UnpicklingError",
    "Error",  # gymnasium.error.Error
)
SMALL = {"categories": ["Mug"], "n_points": 256, "n_cameras": 1}


@dataclass(frozen=True)
class Case:
    name: str
    group: str
    fn: Callable[[Path], tuple[bool, str]] | None  # None: a CLI case (argv)
    match: str | None = None  # regex the error message must match to be clear
    argv: tuple[str, ...] = ()  # CLI cases: the affsim arguments ({work} is replaced)
    command: tuple[str, ...] = ()  # a whole command line, judged like a CLI case (tests)
    ok_stdout: str | None = None  # CLI: exit 0 with stdout matching this is correct behaviour
    timeout_s: float | None = None  # None: the run's timeout


CASES: dict[str, Case] = {}


def add_case(case: Case) -> None:
    """Add one case to ``CASES`` (its name must be new)."""
    if case.name in CASES:
        raise ValueError(f"duplicate case {case.name!r}")
    CASES[case.name] = case


def case(group: str, name: str, match: str | None = None, timeout_s: float | None = None):
    def deco(fn):
        add_case(Case(name, group, fn, match, timeout_s=timeout_s))
        return fn

    return deco


def must_raise(call: Callable[[], object]) -> tuple[bool, str]:
    """For inputs that must be refused: returning at all is a silent acceptance."""
    out = call()
    return False, f"accepted without an error: returned {type(out).__name__}"


class Reduce:
    """Pickles as ``func(*args)``: what a hostile pickle runs when it is loaded."""

    def __init__(self, func, args):
        self.func, self.args = func, args

    def __reduce__(self):
        return (self.func, self.args)
