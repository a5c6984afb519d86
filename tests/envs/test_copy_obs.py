"""copy_obs: the observation copy every env returns."""

from __future__ import annotations

import numpy as np

from affsim.envs.base import copy_obs


def test_copy_obs_copies_arrays_and_keeps_the_rest() -> None:
    obs = {"points": np.arange(6, dtype=np.float32).reshape(2, 3), "instruction": "hold the mug"}
    out = copy_obs(obs)
    assert out.keys() == obs.keys() and out["instruction"] is obs["instruction"]
    assert np.array_equal(out["points"], obs["points"]) and out["points"].dtype == np.float32
    out["points"][0, 0] = 99.0
    assert obs["points"][0, 0] == 0.0 and not np.shares_memory(out["points"], obs["points"])
