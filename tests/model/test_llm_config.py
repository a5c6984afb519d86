"""affsim.model.llm: validation of LlmConfig."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from affsim.model.llm import LlmConfig


def test_config_json_round_trip() -> None:
    cfg = LlmConfig(backend="tiny", num_layers=2, lora_rank=4, lora_targets=("q_proj", "v_proj"))
    back = LlmConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert back == cfg and isinstance(back.lora_targets, tuple)
    assert LlmConfig(lora_targets=["q_proj"]).lora_targets == ("q_proj",)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"backend": "gpt-17"}, r"'gpt-17'.*'smollm2', 'tiny'"),
        ({"backend": ""}, "non-empty"),
        ({"num_layers": 0}, "num_layers.*0"),
        ({"num_layers": True}, "num_layers.*True"),
        ({"num_layers": 2.0}, r"num_layers.*2\.0"),
        ({"lora": "yes"}, "lora.*'yes'"),
        ({"lora_rank": 0}, "lora_rank.*0"),
        ({"lora_alpha": -1}, "lora_alpha.*-1"),
        ({"lora_dropout": 1.0}, r"lora_dropout.*1\.0"),
        ({"lora_targets": ()}, r"lora_targets.*\(\)"),
        ({"lora_targets": ("q_proj", "")}, "lora_targets"),
        ({"dtype": "int8"}, "'int8'"),
        ({"seed": -3}, "seed.*-3"),
    ],
)
def test_config_rejects_bad_values(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        LlmConfig(**kwargs)


def test_config_from_dict_rejects_unknown_keys() -> None:
    with pytest.raises(ValueError, match="lora_rnak"):
        LlmConfig.from_dict({"lora_rnak": 4})


def test_config_accepts_an_existing_folder(tmp_path: Path) -> None:
    assert LlmConfig(backend=str(tmp_path)).backend == str(tmp_path)
