"""benchmarks.noslip: one mug per setting, measured (no numbers are asserted but the bound's)."""

from __future__ import annotations

import pytest

from affsim.benchmarks.noslip import main, measure, report
from affsim.sim.physics import HOLD_SLIP_BOUND


@pytest.mark.slow
def test_the_default_holds_a_mug_within_the_bound_and_the_table_says_so() -> None:
    rows = measure([0, 4], seeds=1, repeats=1)
    assert [r.iterations for r in rows] == [0, 4]
    default = rows[1]
    assert default.held == default.tried == 1 and default.max_slip <= HOLD_SLIP_BOUND
    assert all(r.grasp_steps_per_s > 0 and r.raw_steps_per_s > 0 for r in rows)
    table = report(rows)
    assert "| 4 | 1/1 |" in table and "| 1.00x |" in table and "| yes |" in table


@pytest.mark.parametrize("argv", [["--settings", "a,b"], ["--settings", "-1"], ["--seeds", "0"]])
def test_bad_arguments_are_clear_errors(argv, capsys) -> None:
    with pytest.raises(SystemExit) as e:
        main([*argv, "--no-results"])
    assert e.value.code == 2 and "--s" in capsys.readouterr().err
