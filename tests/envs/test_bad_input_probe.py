"""Bad inputs the probe (benchmarks/bad_inputs/) found accepted: each is now a clear error."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.envs.actions import check_action


@pytest.mark.parametrize(
    "action",
    [np.zeros(6, np.complex64) + 1j, [0, 0, 0, 0, 0, 1j], np.zeros(6, np.complex128)],
)
def test_complex_actions_are_refused_not_truncated(action) -> None:
    # np.asarray(complex, float64) drops the imaginary part with only a warning.
    with pytest.raises(TypeError, match="complex"):
        check_action(action, (6,))


def test_real_actions_still_pass() -> None:
    assert check_action(np.zeros(6, np.int64), (6,)).dtype == np.float64
    assert check_action([0.5] * 6, (6,)).tolist() == [0.5] * 6
