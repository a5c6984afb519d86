"""benchmarks.vector_planning: the three modes run the same episodes to the same outcomes."""

from __future__ import annotations

import pytest

from affsim.benchmarks.vector_planning import MODES, VectorPlanningConfig, report, run

SMALL = (("categories", ("Mug",)), ("n_points", 512), ("n_cameras", 1))


@pytest.mark.slow
@pytest.mark.subprocess
def test_three_modes_agree_and_the_table_says_so() -> None:
    cfg = VectorPlanningConfig(episodes=3, workers=2, env_kwargs=SMALL)  # 3: a padded batch
    rows = run(cfg, verbose=False)
    assert [r.env_id for r in rows] == ["affsim/Touch-v1", "affsim/Grasp-v1"]
    for r in rows:
        assert r.same_outcomes, r
        assert set(r.rates) == set(MODES) and all(v > 0 for v in r.rates.values())
    body = report(cfg, rows, load=0.0)
    assert body.count("| yes |") == 2 and "workers plan / 1 process" in body


def test_config_is_checked() -> None:
    with pytest.raises(ValueError, match="workers >= 2"):
        VectorPlanningConfig(workers=1)
