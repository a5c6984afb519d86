"""The oracle benchmark on Ray gives the local records; ray_map keeps order through a death."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from affsim.benchmarks.oracle import OracleConfig, run
from affsim.ray_backend import ray_map

ray = pytest.importorskip("ray")  # the [ray] extra; scripts/setup.sh installs it

pytestmark = [pytest.mark.subprocess, pytest.mark.slow]


def _square_or_die_once(item: tuple[int, str]) -> int:
    """item ** 2; the worker that first sees item 5 dies (a marker file says it has)."""
    value, marker = item
    if value == 5 and not os.path.exists(marker):
        Path(marker).write_text("died")
        os._exit(1)
    return value * value


def test_ray_map_keeps_the_order_and_reruns_a_dead_workers_chunk(tmp_path: Path) -> None:
    marker = str(tmp_path / "died")
    items = [(i, marker) for i in range(12)]
    got = list(ray_map(_square_or_die_once, items, workers=2, chunk=3))
    assert got == [i * i for i in range(12)]
    assert Path(marker).exists()  # a worker did die, and its chunk ran again


def test_the_oracle_benchmark_on_ray_gives_the_local_records(tmp_path: Path) -> None:
    small = {"grasp_seeds": 1, "touch_seeds": 1, "categories": ("Mug", "Knife")}
    local = run(OracleConfig(**small, out=tmp_path / "local.json"), progress=False)
    on_ray = run(OracleConfig(**small, out=tmp_path / "ray.json", backend="ray"), progress=False)
    assert len(local.records) >= 6 and on_ray.records == local.records
    assert on_ray.body.replace("ray.json", "local.json") == local.body
    assert OracleConfig(backend="ray", address="auto").command.endswith(
        "--backend ray --address auto"
    )
