"""Ray as an optional backend: start or join it with a clear error, and one session per job.

Every ``--backend ray`` job (``affsim eval-policy``, the task suite, the
oracle benchmark, ``affsim dataset build``) goes through :func:`ray_session`:

- ``address=None`` starts a local Ray with ``workers`` CPUs (no dashboard),
  whose workers render headless as this process does;
- ``"auto"`` joins the cluster that ``ray start --head`` started on this
  machine; ``"ray://host:10001"`` connects through Ray Client.

A session already open in this process (a task suite's evaluations, a test's
fixture) is reused and left open.  Ray is imported only here and only when a
job asks for it, so the local backend never needs it.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

__all__ = [
    "BACKENDS",
    "TASK_RETRIES",
    "RayUnavailable",
    "check_backend",
    "import_ray",
    "ray_map",
    "ray_session",
]

TASK_RETRIES = 3  # Ray reruns a task whose worker died this many times

BACKENDS = ("local", "ray")

# No network at run time: Ray's usage-stats report stays off unless the user asks for it.
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
# Ray otherwise swaps builtins.print for its tqdm-safe one in this process for good.
os.environ.setdefault("RAY_TQDM_PATCH_PRINT", "0")


class RayUnavailable(RuntimeError):
    """Ray is not installed, or could not start or be reached; the message says how to fix it."""


def check_backend(backend: str, address: str | None, workers: int) -> None:
    """Raise ValueError naming the fix when a backend's settings do not fit together."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if address is not None and backend != "ray":
        raise ValueError(
            f"--address {address!r} is for --backend ray; add --backend ray or drop it"
        )
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")


def import_ray():
    """The ``ray`` module, or a RuntimeError that says how to install it."""
    try:
        import ray
    except ImportError as err:
        raise RayUnavailable(
            "--backend ray needs Ray: pip install -e '.[ray]' (scripts/setup.sh installs it), "
            "or use --backend local"
        ) from err
    return ray


def _init(ray, workers: int, address: str | None) -> bool:
    """Start (or join) Ray; True when this call started it (and should shut it down)."""
    if ray.is_initialized():
        return False
    try:
        if address is None:
            # address="local": a new Ray of its own even where a cluster runs on this
            # machine (ray.init() alone would join that one, and refuse num_cpus).
            # The workers inherit this process's environment (MUJOCO_GL: importing
            # affsim set it), so they render as it does; a runtime_env saying so
            # would cost its agent ~1.1 s before the first task.
            ray.init(
                address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False
            )
        else:
            ray.init(address=address, log_to_driver=False)
    except Exception as err:  # Ray raises several types for "no cluster there"
        where = "a local Ray" if address is None else f"the Ray cluster at {address!r}"
        raise RayUnavailable(
            f"--backend ray could not start or reach {where} ({type(err).__name__}: {err}); "
            "start one with `ray start --head` and pass --address auto, or use --backend local"
        ) from err
    return True


@contextlib.contextmanager
def ray_session(workers: int, address: str | None = None) -> Iterator[Any]:
    """Ray, started (or joined) for the block and shut down after it if this
    started it: several jobs in one block share one start-up.

    Args:
        workers: CPUs of a local Ray this starts (ignored when joining one).
        address: None (start a local Ray), ``"auto"`` or ``"ray://..."``.
    """
    ray = import_ray()
    started = _init(ray, workers, address)
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()


def _run_chunk(fn: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]:
    return [fn(x) for x in items]


def ray_map(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    *,
    workers: int,
    address: str | None = None,
    chunk: int | None = None,
) -> Iterator[Any]:
    """Yield ``fn(x)`` for every item, in the items' order, computed by Ray tasks.

    ``fn`` must be a module-level function of one picklable item (the workers
    import it) and a pure function of it, so the results do not depend on
    which worker ran what.  The items are cut into chunks of ``chunk``
    (default: about four per worker), each one task, retried by Ray when its
    worker dies.

    Args:
        workers: CPUs of a local Ray this starts (ignored when joining one).
        address: None (start a local Ray), ``"auto"`` or ``"ray://..."``.
    """
    size = chunk or max(1, math.ceil(len(items) / (4 * workers)))
    with ray_session(workers, address) as ray:
        task = ray.remote(num_cpus=1, max_retries=TASK_RETRIES)(_run_chunk)
        fn_ref = ray.put(fn)
        refs = [task.remote(fn_ref, list(items[a : a + size])) for a in range(0, len(items), size)]
        for ref in refs:  # in order; the later tasks run meanwhile
            yield from ray.get(ref)
