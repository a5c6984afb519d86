"""benchmarks.ddp: steps/s off a run's log, and the table it writes."""

from __future__ import annotations

import pytest

from affsim.benchmarks.ddp import report, steps_per_second, train_args


def test_steps_per_second_leaves_the_first_step_out() -> None:
    rows = [{"step": 1, "wall_s": 5.0}, {"step": 2, "wall_s": 6.0}, {"step": 4, "wall_s": 7.0}]
    assert steps_per_second(rows) == pytest.approx(1.5)


def test_the_table_compares_every_mode_with_one_process(tmp_path) -> None:
    mode = {"loss_diff_1": 0.0, "loss_diff_5": 0.0, "loss_diff": 0.0}
    res = {
        "batch_s": 0.005,
        "modes": {
            "1 process": {"steps_per_s": 2.0, **mode},
            "1 process, 1 thread": {"steps_per_s": 1.0, **mode, "loss_diff": 1e-3},
            "torchrun 2": {"steps_per_s": 1.5, **mode, "loss_diff_1": 3e-7},
        },
    }
    body = report(10, 8, 1024, res, load=0.5)
    assert "| torchrun 2 | 1.500 | 0.75x | 3.0e-07 | 0.0e+00 | 0.0e+00 |" in body
    assert "| 1 process, 1 thread | 1.000 | 0.50x |" in body
    assert "0.8% of a torchrun 2 step" in body  # 5 ms of 667
    args = train_args(tmp_path, tmp_path / "out", 10, 8, 1024)
    assert args[0] == "train" and args[args.index("--batch-size") + 1] == "8"
