"""Fixtures of the env tests (helpers live in tests/envs/helpers.py)."""

from __future__ import annotations

import pytest

from tests.envs.helpers import ENV_IDS


@pytest.fixture(params=ENV_IDS)
def env_id(request) -> str:
    return request.param
