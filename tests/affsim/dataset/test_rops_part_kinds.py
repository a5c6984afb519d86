"""ROPS targets the numbered parts of one kind (a cabinet's door_0, door_1) together."""

from __future__ import annotations

import numpy as np

from affsim import instructions
from affsim.dataset.build import BuildConfig, build
from affsim.dataset.reader import RopsDataset


def test_part_kind_drops_only_a_trailing_number() -> None:
    assert instructions.part_kind("door_handle_1") == "door_handle"
    assert instructions.part_kind("drawer_12") == "drawer"
    assert instructions.part_kind("handle") == "handle"
    assert instructions.part_kind("top_2_tier") == "top_2_tier"


def test_rops_items_are_part_kinds_with_every_numbered_part_in_the_mask(tmp_path) -> None:
    cfg = BuildConfig(out=str(tmp_path), shapes_per_category=3, categories=("StorageFurniture",), shard_size=3)
    build(cfg, progress=False)
    seen_multi = False
    for split in ("train", "val", "test"):
        ds = RopsDataset(tmp_path, split)
        for i in range(len(ds)):
            it = ds[i]
            assert not it.part[-1].isdigit()
            assert it.part.replace("_", " ") in it.expression  # "the drawer handle", not "... handle 0"
            members = ds._index[i][4]  # the part ids the item's mask is made of
            names = str(ds._cache.get(ds._index[i][0])["part_names"][ds._index[i][1]]).split("|")
            assert {instructions.part_kind(names[m]) for m in members} == {it.part}
            seen_multi |= len(members) > 1
            assert int(np.sum(it.mask)) >= 1
    assert seen_multi, "no cabinet in the sample has two doors or drawers"
