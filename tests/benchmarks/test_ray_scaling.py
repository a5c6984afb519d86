"""benchmarks.ray_scaling: the three modes give the same records, and the table says so."""

from __future__ import annotations

import pytest

from affsim.benchmarks.ray_scaling import measure, report

pytest.importorskip("ray")

SMALL = {"categories": ["Mug"], "n_points": 512, "n_cameras": 1}


@pytest.mark.slow
@pytest.mark.subprocess
def test_local_and_ray_modes_agree(tmp_path) -> None:
    rates, same = measure("affsim/Touch-v1", 3, tmp_path, SMALL)
    assert same and set(rates) == {"local", "ray 1", "ray 2"} and min(rates.values()) > 0
    body = report(3, {"affsim/Touch-v1": (rates, same)}, load=0.0)
    assert "| affsim/Touch-v1 |" in body and body.rstrip().endswith("| yes |")
