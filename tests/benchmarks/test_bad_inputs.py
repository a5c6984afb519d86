"""benchmarks.bad_inputs: hangs, crashes, tracebacks and silent acceptance are told apart."""

from __future__ import annotations

import sys

import pytest

from affsim.benchmarks.bad_inputs import CASES, GROUPS, Case, classify, report_body, run_case


def _cmd(tmp_path, code: str, timeout_s: float = 20.0):
    c = Case(
        "probe", "CLI arguments", None, command=(sys.executable, "-c", code), timeout_s=timeout_s
    )
    return run_case(c, tmp_path, tmp_path, timeout_s)


@pytest.mark.subprocess
def test_a_sleeping_child_is_a_hang(tmp_path) -> None:
    r = _cmd(tmp_path, "import time; time.sleep(30)", timeout_s=2)
    assert r.outcome == "hang" and r.seconds == 2


@pytest.mark.subprocess
def test_an_aborting_child_is_a_crash(tmp_path) -> None:
    assert _cmd(tmp_path, "import os; os.abort()").outcome == "crash"


@pytest.mark.subprocess
def test_a_traceback_and_a_silent_exit_0_are_failures(tmp_path) -> None:
    assert _cmd(tmp_path, "raise ValueError('bad')").outcome == "traceback"
    assert _cmd(tmp_path, "print('fine')").outcome == "silent wrong result"


@pytest.mark.subprocess
def test_a_one_line_error_is_clear(tmp_path) -> None:
    code = (
        "import sys; print('affsim: error: --episodes must be >= 1', file=sys.stderr); sys.exit(2)"
    )
    r = _cmd(tmp_path, code)
    assert r.outcome == "clear error" and "exit 2" in r.detail
    assert _cmd(tmp_path, "import sys; sys.exit(3)").outcome == "unclear error"


def _raised(type_name: str, mro: list[str], message: str) -> dict:
    return {"status": "raised", "type": type_name, "mro": mro, "message": message}


def test_classify_python_results() -> None:
    c = Case("x", "env kwargs", None, match="n_points")
    ok = _raised("ValueError", ["ValueError", "Exception"], "n_points must be in 1..65536, got 0")
    assert classify(c, ok)[0] == "clear error"
    vague = _raised("ValueError", ["ValueError", "Exception"], "bad value")
    assert classify(c, vague)[0] == "unclear error"
    internal = _raised("KeyError", ["KeyError", "LookupError", "Exception"], "'n_points'")
    assert classify(c, internal)[0] == "unclear error"
    assert (
        classify(c, {"status": "returned", "ok": False, "detail": "x"})[0] == "silent wrong result"
    )
    assert classify(c, {"status": "returned", "ok": True, "detail": "x"})[0] == "correct behaviour"


@pytest.mark.subprocess
def test_a_real_case_runs_in_a_child(tmp_path) -> None:
    r = run_case(CASES["pickle calls os.system"], tmp_path, tmp_path, 60)
    assert r.outcome == "clear error", r


def test_every_group_has_cases_and_the_issue_s_cli_inputs_are_there() -> None:
    assert {c.group for c in CASES.values()} == set(GROUPS)
    argvs = [" ".join(c.argv) for c in CASES.values() if c.group == "CLI arguments"]
    for needle in (
        "--env affsim/Grasp-v1",
        "--env affsim/Grasp-v9",
        "--env affsim/GraspControl-v0",
        "evil.pkl",
        "--predictor no_such_module_xyz:Factory",
        "--data {work}/missing",
        "--episodes abc",
    ):
        assert any(needle in a for a in argvs), needle


def test_the_report_counts_by_group_and_outcome(tmp_path) -> None:
    from affsim.benchmarks.bad_inputs import Result

    rs = [
        Result("a", "pickles", "clear error", "", 1.0),
        Result("b", "pickles", "hang", "", 2.0),
        Result("c", "CLI arguments", "correct behaviour", "", 1.0),
    ]
    body = report_body(rs, 60)
    assert "**2 of 3 (67%) clear error or correct behaviour**" in body
    assert "| pickles | 2 | 1 | 0 | 0 | 0 | 0 | 1 | 0 |" in body


@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.parametrize("name", ["Touch-v0: action nan", "Touch-v0: action complex"])
def test_env_action_cases_are_clear_errors(tmp_path, name) -> None:
    assert run_case(CASES[name], tmp_path, tmp_path, 60).outcome == "clear error"
