"""Fixtures of the env tests (helpers live in env_fixtures.py: a module named
conftest would clash with the other test folders' conftest files)."""

from __future__ import annotations

import pytest
from env_fixtures import ENV_IDS


@pytest.fixture(params=ENV_IDS)
def env_id(request) -> str:
    return request.param
