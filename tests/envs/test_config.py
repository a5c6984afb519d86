"""EnvConfig: validation that quotes the bad value, pairs, split seeds, JSON kwargs."""

from __future__ import annotations

import itertools
import json

import pytest

from affsim.envs.config import GRASP_PAIRS, SPLIT_OFFSETS, TOUCH_PAIRS, EnvConfig


def test_defaults_cover_every_pair_of_the_task() -> None:
    assert len(EnvConfig(task="touch").pairs()) == sum(len(v) for v in TOUCH_PAIRS.values())
    grasp = EnvConfig(task="grasp").pairs()
    assert ("Mug", "grasp") in grasp and ("Door", "open") not in grasp
    assert {c for c, _ in grasp} == set(GRASP_PAIRS)


def test_filters_and_canonical_names() -> None:
    cfg = EnvConfig(task="touch", categories=["mug", "Knife"], affordances=["grasp"])
    assert cfg.categories == ("Mug", "Knife")
    assert cfg.pairs() == (("Mug", "grasp"), ("Knife", "grasp"))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"task": "grasp", "categories": ["Door"]}, "Door"),
        ({"task": "touch", "categories": ["Teapot"]}, "Teapot"),
        ({"task": "touch", "categories": ["Knife"], "affordances": ["pour"]}, "no touch pair"),
        ({"task": "touch", "split": "dev"}, "'dev'"),
        ({"task": "touch", "instruction_split": "paraphrase", "style": "template"}, "paraphrase"),
        ({"task": "touch", "style": "poem"}, "'poem'"),
        ({"task": "touch", "n_points": 0}, "0"),
        ({"task": "touch", "n_cameras": 9}, "9"),
        ({"task": "touch", "dropout": 1.5}, "1.5"),
        ({"task": "touch", "objects_per_split": 2_000_000}, "2000000"),
    ],
)
def test_bad_values_are_quoted(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        EnvConfig(**kwargs)


def test_unknown_kwarg_lists_the_valid_ones() -> None:
    with pytest.raises(TypeError, match="n_points"):
        EnvConfig.from_kwargs("touch", {"num_points": 512})


def test_split_seeds_are_disjoint_ranges() -> None:
    n = 1000
    seeds = {
        s: {
            EnvConfig(task="touch", split=s, objects_per_split=n).object_seed(k) for k in (0, n - 1)
        }
        for s in SPLIT_OFFSETS
    }
    assert seeds["train"] == {0, n - 1}
    assert seeds["test"] == {2_000_000, 2_000_000 + n - 1}
    ranges = sorted((min(v), max(v)) for v in seeds.values())
    assert all(a[1] < b[0] for a, b in itertools.pairwise(ranges))
    with pytest.raises(ValueError, match="1000"):
        EnvConfig(task="touch", objects_per_split=n).object_seed(n)


def test_kwargs_round_trip_through_json() -> None:
    cfg = EnvConfig(task="grasp", categories=["Mug"], elevation=(30, 60), depth_noise=0.001)
    kw = json.loads(json.dumps(cfg.to_kwargs()))
    assert EnvConfig.from_kwargs("grasp", kw) == cfg
