"""examples/bring_your_own_object.py runs as printed (issue 15 item 6)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "bring_your_own_object.py"


def _example():
    spec = importlib.util.spec_from_file_location("bring_your_own_object", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_example_imports_draws_and_grasps_the_kettle(tmp_path, shared_cache, capsys) -> None:
    rates = _example().main(tmp_path, episodes=2, model=None)
    printed = capsys.readouterr().out
    assert "Kettle: parts body, spout, handle" in printed and "mass 0.800 kg" in printed
    assert (tmp_path / "kettle_grasp.png").stat().st_size > 10_000
    assert (tmp_path / "lib" / "kettle" / "object.json").is_file()
    assert rates == {"oracle": 1.0}


@pytest.mark.real_llm
@pytest.mark.slow
def test_the_example_with_the_trained_model(tmp_path, shared_cache) -> None:
    # ~10 s: loads the default 3D-ADLLM (on 10 episodes it grasped the handle in 3, the
    # oracle in 10).
    model = "affsim.benchmarks.tasks:adllm"
    rates = _example().main(tmp_path, episodes=2, model=model)
    assert set(rates) == {"oracle", model} and 0.0 <= rates[model] <= 1.0
