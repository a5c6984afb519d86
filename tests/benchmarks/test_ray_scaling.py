"""benchmarks.ray_scaling: local, a Ray it starts and a two-node Ray cluster on this
machine give the same records, and the table says so."""

from __future__ import annotations

import pytest

from affsim.benchmarks.ray_scaling import (
    dataset_rates,
    dataset_report,
    measure,
    overhead,
    overhead_report,
    report,
)

pytest.importorskip("ray")

SMALL = {"categories": ["Mug"], "n_points": 512, "n_cameras": 1}


@pytest.mark.slow
@pytest.mark.subprocess
def test_local_and_ray_modes_agree(tmp_path) -> None:
    modes = ("local", "ray 1", "2 nodes warm")
    rates, same = measure("affsim/Touch-v1", 3, tmp_path, SMALL, modes=modes)
    assert same and tuple(rates) == modes and min(rates.values()) > 0
    body = report(3, {"affsim/Touch-v1": (rates, same)}, load=0.0)
    assert "| ray 1 / local |" in body and "2 nodes / ray 1 warm" not in body
    assert "| affsim/Touch-v1 |" in body and body.rstrip().endswith("| yes |")


@pytest.mark.slow
@pytest.mark.subprocess
def test_dataset_modes_build_the_same_bytes(tmp_path) -> None:
    rates, same = dataset_rates(3, tmp_path, categories=("Mug", "Knife"))
    assert (
        same
        and set(rates) == {"1 process", "pool of 2", "ray 2", "ray 2 warm"}
        and min(rates.values()) > 0
    )
    table = dataset_report(3, rates, same)
    assert table.rstrip().endswith("| yes |") and "ray 2 / 1" in table


@pytest.mark.slow
@pytest.mark.subprocess
def test_interleaved_overhead_rounds_agree(tmp_path) -> None:
    pairs, same = overhead("affsim/Touch-v1", 2, 2, tmp_path, SMALL)
    assert same and len(pairs) == 2 and min(min(p) for p in pairs) > 0
    body = overhead_report(2, {"affsim/Touch-v1": (pairs, same)}, load=0.0)
    row = next(line for line in body.splitlines() if line.startswith("| affsim/Touch-v1"))
    assert row.endswith("| yes |") and row.count("x") >= 3  # two rounds' ratios and the median
