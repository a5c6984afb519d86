"""eval-policy's records and summary on affsim/Push-v0 carry the joints; other ids' do not.

(The CLI run on affsim/Open-v0 is tests/envs/test_articulated_envs.py's.)
"""

from __future__ import annotations

import json

import pytest

from affsim.envs.eval_episodes import ARTICULATED_RECORD_KEYS
from affsim.envs.evaluate import EvalConfig, format_summary, run

# Small clouds: these check the report's plumbing, not the oracle's rate.
SMALL = {"n_points": 1024, "n_cameras": 1}


def _eval(tmp_path, env: str, policy: str, **kwargs):
    return run(
        EvalConfig(
            env=env,
            policy=policy,
            episodes=2,
            out=str(tmp_path / "e.json"),
            env_kwargs={**SMALL, **kwargs},
            progress=False,
        )
    )


def test_push_records_and_summary_carry_the_joints(tmp_path) -> None:
    res = _eval(tmp_path, "affsim/Push-v0", "oracle")
    data = json.loads(res.out.read_text())
    want = set(ARTICULATED_RECORD_KEYS) - {"pushed"}  # a pull's alone
    for r in data["records"]:
        assert want <= set(r), want - set(r)
        assert r["category"] == "Door" and r["joint_kind"] == "hinge" and r["stop"]
        assert r["joint_motion"] is not None and r["required_motion"] > 0
    kinds = data["per_joint_kind"]
    assert sum(k["episodes"] for k in kinds.values()) == 2
    assert sum(k["successes"] for k in kinds.values()) == data["successes"]
    assert sum(data["stops"].values()) == 2
    assert data["moved_enough_rate"] == pytest.approx(
        sum(r["terms"]["moved_enough"] for r in data["records"]) / 2
    )
    text = format_summary(res)
    assert "per category:" in text and "per joint kind: hinge" in text
    lines = [json.loads(x) for x in res.out.with_suffix(".jsonl").read_text().splitlines()]
    assert [x for x in lines if "episode" in x] == data["records"]


def test_other_ids_reports_have_no_joint_entries(tmp_path) -> None:
    res = _eval(tmp_path, "affsim/Touch-v1", "random", categories=["Mug"])
    assert not any(k in r for r in res.records for k in ARTICULATED_RECORD_KEYS)
    assert not {"per_joint_kind", "moved_enough_rate", "stops"} & set(res.summary)
    assert "per joint kind" not in format_summary(res)
