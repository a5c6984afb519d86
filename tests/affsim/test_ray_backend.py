"""affsim.ray_backend: a local Ray's workers see this process's settings, and
a session open in the process is joined, not restarted."""

from __future__ import annotations

import os

import pytest

from affsim.ray_backend import ray_map, ray_session

ray = pytest.importorskip("ray")  # the [ray] extra; scripts/setup.sh installs it

pytestmark = [pytest.mark.subprocess]


def _env_of_worker(name: str) -> tuple[str | None, int]:
    return os.environ.get(name), os.getpid()


def test_workers_render_as_this_process_does(monkeypatch) -> None:
    # MuJoCo reads MUJOCO_GL once: a worker left on another backend would
    # render nothing headless.  The variable reaches the workers without a
    # runtime_env (it is inherited through the raylet).
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    with ray_session(1) as session:
        got = list(ray_map(_env_of_worker, ["MUJOCO_GL"] * 2, workers=1, chunk=1))
        assert session.is_initialized()  # ray_map joined the open session ...
    assert not ray.is_initialized()  # ... and the session's owner shut it down
    assert [g[0] for g in got] == ["osmesa", "osmesa"]
    assert all(pid != os.getpid() for _, pid in got)
