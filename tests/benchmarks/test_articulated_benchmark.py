"""benchmarks/articulated.py: its bars read the records right, and a tiny run goes end to end."""

from __future__ import annotations

import json

import pytest

from affsim.benchmarks import articulated as art


def _rec(env: str, policy: str, category: str, success: bool, **kw) -> dict:
    rec = {
        "env": env, "policy": policy, "category": category, "success": success, "joint_kind": "hinge",
        "stop": "distance" if success else "lost", "planned": True, "blowup": "", "nan": False,
        "max_excess": {"door": 0.0}, "past_range": [],
    }
    return {**rec, **kw}


def _records(open_ok: int, push_ok: int, random_ok: int = 0, **extra) -> list[dict]:
    recs = [_rec("affsim/Open-v0", "oracle", c, i < open_ok) for c in ("Door", "Microwave") for i in range(10)]
    recs += [_rec("affsim/Push-v0", "oracle", "Door", i < push_ok) for i in range(10)]
    recs += [_rec("affsim/Open-v0", "random", "Door", i < random_ok) for i in range(10)]
    recs[0].update(extra)
    return recs


def test_bars_follow_the_records() -> None:
    _, bars = art.tables(_records(open_ok=10, push_ok=9))
    assert bars == {"open_per_category": True, "open_overall": True, "push": True, "random": True, "no_blowup": True}
    _, bars = art.tables(_records(open_ok=8, push_ok=8, random_ok=2))
    assert not bars["open_per_category"] and not bars["open_overall"] and not bars["push"] and not bars["random"]
    _, bars = art.tables(_records(open_ok=10, push_ok=10, blowup="penetration"))
    assert not bars["no_blowup"]
    _, bars = art.tables(_records(open_ok=10, push_ok=10, past_range=["door"], max_excess={"door": 0.05}))
    assert not bars["no_blowup"]


def test_the_table_names_every_group_and_the_failures_by_stop() -> None:
    body, _ = art.tables(_records(open_ok=7, push_ok=10))
    assert "| affsim/Open-v0 | oracle | Door | hinge | 7/10 = 70%" in body
    assert "lost 3" in body and "Over 30 oracle episodes: 0 blow-ups" in body


@pytest.mark.slow
@pytest.mark.subprocess
def test_a_tiny_run_writes_its_records(tmp_path) -> None:
    cfg = art.ArticulatedConfig(
        open_episodes=1, push_episodes=1, random_episodes=2, cost_episodes=0, workers=1, figure=False,
        out=tmp_path / "articulated.json",
    )
    records, body, bars = art.run(cfg, progress=False)
    assert len(records) == len(art.jobs(cfg)) == 5 + 1 + 4
    assert json.loads(cfg.out.read_text()) == records
    assert {r["env"] for r in records} == {"affsim/Open-v0", "affsim/Push-v0"}
    assert all(isinstance(r["success"], bool) and r["seconds"] > 0 for r in records)
    assert "Per-episode records" in body and set(bars) >= {"push", "random", "no_blowup"}
