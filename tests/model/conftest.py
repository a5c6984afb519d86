"""Session fixtures of the model tests: the tiny dataset and the tiny LLM, built once."""

from __future__ import annotations

from pathlib import Path

import pytest

from affsim.model.llm import LlmBundle, LlmConfig, load_llm
from tests.model.helpers import build_tiny_dataset


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory) -> Path:
    """The tiny Mug/Knife dataset (:func:`tests.model.helpers.build_tiny_dataset`),
    built once per session (per xdist worker) for every test that only reads it."""
    return build_tiny_dataset(tmp_path_factory.mktemp("tiny_ds"))


@pytest.fixture(scope="session")
def tiny_llm() -> LlmBundle:
    """The tiny random Llama with SmolLM2's tokenizer, loaded once per session.

    Shared: use it only to read (tokenise, run forward); a test that changes
    weights or trains loads its own with ``load_llm``.
    """
    return load_llm(LlmConfig(backend="tiny"))
