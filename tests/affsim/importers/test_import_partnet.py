"""PartNet shape folders: part tree -> labelled parts."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from affsim import vocab
from affsim.importers import PARTNET_AFFORDANCES, load_partnet_folder, partnet_parts


def _box_y_up(extents, centre) -> trimesh.Trimesh:
    """A box given in z-up coordinates, written y-up as PartNet stores shapes."""
    b = trimesh.creation.box(extents=extents)
    b.apply_translation(centre)
    v = b.vertices
    b.vertices = np.stack([v[:, 0], v[:, 2], -v[:, 1]], axis=1)
    return b


@pytest.fixture
def chair_folder(tmp_path):
    (tmp_path / "objs").mkdir()
    # Normalised units, as in PartNet: seat 1.0 wide, legs below, a small box behind.
    _box_y_up([1.0, 1.0, 0.1], [0, 0, 0.5]).export(tmp_path / "objs" / "new-0.obj")
    _box_y_up([0.1, 0.1, 0.45], [0.4, 0.4, 0.225]).export(tmp_path / "objs" / "new-1.obj")
    _box_y_up([0.2, 0.1, 0.1], [0, -0.45, 0.6]).export(tmp_path / "objs" / "new-2.obj")
    tree = [
        {
            "name": "chair",
            "id": 0,
            "objs": ["new-0", "new-1", "new-2"],  # parents list their descendants' objs
            "children": [
                {
                    "name": "chair_seat",
                    "objs": ["new-0"],
                    "children": [{"name": "seat_surface", "objs": ["new-0"]}],
                },
                {
                    "name": "chair_base",
                    "objs": ["new-1"],
                    "children": [
                        {
                            "name": "regular_leg_base",
                            "children": [{"name": "leg", "objs": ["new-1"]}],
                        }
                    ],
                },
                {"name": "Mystery Part", "objs": ["new-2"]},
            ],
        }
    ]
    (tmp_path / "result.json").write_text(json.dumps(tree))
    return tmp_path


def test_partnet_folder_loads_with_mapped_parts(chair_folder) -> None:
    with pytest.warns(UserWarning, match="chair/mystery_part"):
        obj = load_partnet_folder(chair_folder, "chair", collision="hull")
    assert obj.category == "Chair"
    assert obj.part("seat_surface").affordances == {"sit"}
    assert obj.part("leg").affordances == {"move"}
    assert obj.part("mystery_part").affordances == frozenset()
    assert obj.params["partnet_unmapped"] == "chair/mystery_part"
    # y-up file -> z up; normalised units -> the Chair's typical 0.9 m.
    assert obj.extents.max() == pytest.approx(0.9, rel=1e-6)
    assert obj.bounds[0][2] == pytest.approx(0.0, abs=1e-9)
    seat, leg = obj.part("seat_surface").mesh, obj.part("leg").mesh
    assert seat.bounds[0][2] > leg.bounds[0][2]  # the legs are below the seat
    assert seat.extents[2] == pytest.approx(0.1 * 0.9, rel=1e-6)  # 0.1 thick, 0.9 m per unit


def test_deepest_mapping_and_parent_keys() -> None:
    tree = [
        {
            "name": "door_set",
            "children": [
                {"name": "door", "objs": ["a"], "children": [{"name": "handle", "objs": ["b"]}]},
                {"name": "frame", "children": [{"name": "handle", "objs": ["c"]}]},
            ],
        }
    ]
    parts = partnet_parts(tree, "Door")
    assert parts.groups == {"door": ("a",), "handle": ("b", "c")}
    assert parts.affordances["handle"] == {"open", "pull"}
    custom = {"door": ("push",), "frame/handle": ("pull",), "handle": ("open",)}
    parts = partnet_parts(tree, "Door", custom)
    assert parts.affordances["handle"] == {"open"}
    assert parts.affordances["handle_2"] == {"pull"}
    assert parts.groups["handle_2"] == ("c",)


def test_table_covers_every_category_with_its_own_affordances() -> None:
    assert set(PARTNET_AFFORDANCES) == set(vocab.CATEGORIES)
    for category, table in PARTNET_AFFORDANCES.items():
        allowed = set(vocab.category_affordances(category))
        used = {a for affs in table.values() for a in affs}
        assert used <= allowed, (category, used - allowed)
        assert all(k == k.lower() and " " not in k for k in table), category


def test_missing_files_are_named(tmp_path, chair_folder) -> None:
    with pytest.raises(FileNotFoundError, match=r"result\.json"):
        load_partnet_folder(tmp_path / "nowhere", "Chair")
    (chair_folder / "objs" / "new-1.obj").unlink()
    with pytest.raises(FileNotFoundError, match="new-1"):
        load_partnet_folder(chair_folder, "Chair", collision="hull")
