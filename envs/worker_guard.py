"""An ``AsyncVectorEnv`` that says so when a worker process dies, and closes without hanging.

Gymnasium's ``AsyncVectorEnv`` reads each worker's reply from a pipe: when a
worker is killed (SIGKILL, the OOM killer) the next ``step`` or ``reset``
raises a bare ``ConnectionResetError`` or ``EOFError`` that names neither the
worker nor what to do, and a plain ``close()`` then waits forever for the dead
worker's reply to "close" (measured by ``python -m affsim.benchmarks.vector_fault``).
:func:`affsim.envs.make_vec` builds this subclass instead: the same vector env,
whose pipe failures become a :class:`WorkerDiedError` naming the workers and
their exit codes, after the env has closed itself (the live workers
terminated), and whose ``close()`` never waits on a dead worker.

``gym.make_vec(..., vectorization_mode="async")`` builds Gymnasium's own class,
which affsim does not replace.
"""

from __future__ import annotations

import signal
import time
from typing import Any

import gymnasium as gym

# what a dead worker's pipe raises in the parent
PIPE_FAILURES = (EOFError, ConnectionError, BrokenPipeError)


class WorkerDiedError(ConnectionError):
    """A vector-env worker process died; the vector env is closed (make a new one)."""


def _exit(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


class GuardedAsyncVectorEnv(gym.vector.AsyncVectorEnv):
    """``AsyncVectorEnv`` with clear worker-death errors and a close that cannot hang."""

    def _dead_workers(self) -> list[tuple[int, int | None]]:
        return [(i, p.exitcode) for i, p in enumerate(self.processes) if not p.is_alive()]

    def _worker_died(self, call: str, err: BaseException) -> WorkerDiedError:
        # the pipe can fail a moment before the dead process is reaped: wait up to
        # 2 s for it, so the message can name it
        deadline = time.monotonic() + 2.0
        while not self._dead_workers() and time.monotonic() < deadline:
            time.sleep(0.05)
        dead = self._dead_workers()
        who = ", ".join(f"worker {i} (pid {self.processes[i].pid}, {_exit(c)})" for i, c in dead)
        self.close(terminate=True)
        return WorkerDiedError(
            f"{who or 'a worker'} of this {self.num_envs}-env AsyncVectorEnv died during "
            f"{call} ({type(err).__name__}: {err}); the vector env is closed: make a new one "
            "(episodes are seeded, so reset(seed=...) replays them; affsim eval-policy "
            "retries a dead worker's episodes by itself)"
        )

    # sending to a dead worker fails too (BrokenPipeError), before any wait
    def reset_async(self, *args: Any, **kwargs: Any) -> None:
        try:
            super().reset_async(*args, **kwargs)
        except PIPE_FAILURES as err:
            raise self._worker_died("reset", err) from err

    def step_async(self, *args: Any, **kwargs: Any) -> None:
        try:
            super().step_async(*args, **kwargs)
        except PIPE_FAILURES as err:
            raise self._worker_died("step", err) from err

    def call_async(self, *args: Any, **kwargs: Any) -> None:
        try:
            super().call_async(*args, **kwargs)
        except PIPE_FAILURES as err:
            raise self._worker_died("call", err) from err

    def reset_wait(self, *args: Any, **kwargs: Any):
        try:
            return super().reset_wait(*args, **kwargs)
        except PIPE_FAILURES as err:
            raise self._worker_died("reset", err) from err

    def step_wait(self, *args: Any, **kwargs: Any):
        try:
            return super().step_wait(*args, **kwargs)
        except PIPE_FAILURES as err:
            raise self._worker_died("step", err) from err

    def call_wait(self, *args: Any, **kwargs: Any):
        try:
            return super().call_wait(*args, **kwargs)
        except PIPE_FAILURES as err:
            raise self._worker_died("call", err) from err

    def close_extras(self, timeout: float | None = None, terminate: bool = False) -> None:
        # a dead worker never answers "close": terminate the rest instead of waiting
        super().close_extras(timeout, terminate or bool(self._dead_workers()))
