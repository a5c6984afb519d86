"""Dataset build (determinism, splits, resume), reader and format round trips."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from affsim import instructions, vocab
from affsim.dataset import affordancenet as an
from affsim.dataset.build import BuildConfig, assign_splits, build, build_shard, plan
from affsim.dataset.convert import export_split, import_pickles
from affsim.dataset.reader import IrasDataset, RopsDataset

CATS = ("Mug", "Knife")


def _cfg(out: Path, **kw) -> BuildConfig:
    return BuildConfig(
        out=str(out), **{"shapes_per_category": 5, "categories": CATS, "shard_size": 2, **kw}
    )


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ds")
    build(_cfg(out), progress=False)
    return out


def test_manifest_counts_and_disjoint_splits(dataset: Path) -> None:
    m = json.loads((dataset / "manifest.json").read_text())
    assert (
        m["format"] == "affsim-dataset-v1" and m["seed"] == 0 and m["views"] == ["full", "partial"]
    )
    assert sum(m["shapes_per_split"].values()) == 10
    ids = {
        s: {i for sh in m["shards"] if sh["split"] == s for i in sh["shape_ids"]}
        for s in ("train", "val", "test")
    }
    assert (
        not ids["train"] & ids["test"]
        and not ids["train"] & ids["val"]
        and not ids["val"] & ids["test"]
    )
    assert m["shapes_per_affordance"]["train"]["grasp"] == m["shapes_per_split"]["train"]
    assert m["shapes_per_category"]["test"]["Mug"] >= 1


@pytest.mark.slow
def test_build_is_deterministic_and_resumes(dataset: Path, tmp_path: Path) -> None:
    other = tmp_path / "again"
    cfg = _cfg(other)
    specs = plan(cfg)
    # simulate an interruption: two shards were written, then the process died
    for spec in specs[:2]:
        build_shard(cfg, spec)
    (other / "build_config.json").write_text(json.dumps(cfg.identity()))
    res = build(cfg, progress=False)
    assert res.skipped_shards == 2 and res.built_shards == len(specs) - 2
    for spec in specs:
        with np.load(dataset / spec.relpath) as a, np.load(other / spec.relpath) as b:
            assert a.files == b.files
            for k in a.files:
                assert np.array_equal(a[k], b[k]), (spec.relpath, k)


@pytest.mark.slow
def test_resume_with_other_settings_is_refused(dataset: Path) -> None:
    with pytest.raises(ValueError, match="other settings"):
        build(_cfg(dataset, seed=3), progress=False)


def test_partial_views_are_partial(dataset: Path) -> None:
    m = json.loads((dataset / "manifest.json").read_text())
    with np.load(dataset / m["shards"][0]["path"]) as z:
        full, part, dirs = z["full_points"][0], z["partial_points"][0], z["view_dirs"][0]
    assert part.shape == (4, 2048, 3) and part.dtype == np.float32
    tree = cKDTree(full)
    radius = 2.0 * np.median(tree.query(full, k=2)[0][:, 1])
    seen = np.zeros(len(full), dtype=bool)
    for k in range(4):
        assert np.isclose(np.linalg.norm(dirs[k]), 1.0, atol=1e-5)
        near = cKDTree(part[k]).query(full)[0] < radius
        # a view covers only part of the surface; the four together cover more
        assert near.mean() < 0.85, near.mean()
        seen |= near
        assert len(np.unique(part[k], axis=0)) > 1500
    assert seen.mean() > 0.8


def test_splits_are_by_shape_and_cover_all() -> None:
    cfg = BuildConfig(out="/nonexistent", shapes_per_category=20)
    s = assign_splits(cfg, "Mug")
    assert sorted(s["train"] + s["val"] + s["test"]) == list(range(20))
    assert len(s["train"]) == 14 and len(s["val"]) == 2 and len(s["test"]) == 4


def test_iras_reader_items(dataset: Path) -> None:
    train = IrasDataset(dataset, "train", views=("full", "partial"), rng_seed=0)
    item = train[0]
    assert (
        item.points.shape == (2048, 3)
        and item.mask.shape == (2048,)
        and item.mask.dtype == np.bool_
    )
    assert item.answer == "Sure, it is <AFF>."
    assert item.affordance in vocab.category_affordances(item.category)
    assert 0 < item.mask.mean() < 1 and np.all(item.soft[item.mask] == 1.0)
    questions = set()
    for epoch in range(6):
        train.set_epoch(epoch)
        questions.add(train[0].question)
    assert len(questions) > 1, "training draws a new question per epoch"
    test = IrasDataset(dataset, "test")
    assert test[0].question == IrasDataset(dataset, "test")[0].question, (
        "evaluation question is fixed"
    )
    open_set = IrasDataset(dataset, "test", instruction_split="open", style="reasoning")
    for i in range(len(open_set)):
        it = open_set[i]
        assert it.question not in instructions.instructions(it.category, it.affordance, "train")


def test_rops_reader_items(dataset: Path) -> None:
    rops = RopsDataset(dataset, "train", views=("partial",))
    item = rops[0]
    assert item.mask.sum() >= 10 and item.part in item.expression
    assert item.view.startswith("partial-")


def test_reader_errors(dataset: Path, tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="affsim dataset build"):
        IrasDataset(tmp_path, "train")
    with pytest.raises(ValueError, match="unknown split"):
        IrasDataset(dataset, "holdout")


@pytest.mark.parametrize("layout", an.LAYOUTS)
def test_affordancenet_round_trip(dataset: Path, tmp_path: Path, layout: str) -> None:
    pkl = export_split(dataset, "train", tmp_path / "train.pkl", layout)
    shapes = an.read_pickle(pkl)
    raw = pickle.loads(pkl.read_bytes())
    assert isinstance(raw, list) and {
        "shape_id",
        "semantic class",
        "affordance",
        "full_shape",
        "partial",
    } <= set(raw[0])
    if layout == "affordancenet":
        assert set(raw[0]["full_shape"]["label"]) == {
            vocab.CANONICAL_TO_FILE_KEY[a] for a in shapes[0].affordances
        }
    else:
        assert raw[0]["full_shape"]["label"].shape == (2048,)
    imported = tmp_path / "imported"
    import_pickles({"train": pkl}, imported)
    a = IrasDataset(dataset, "train", views=("full",))
    b = IrasDataset(imported, "train", views=("full",))
    if layout == "affordancenet":
        assert len(a) == len(b)
        for i in range(len(a)):
            assert np.array_equal(a[i].points, b[i].points) and np.array_equal(a[i].mask, b[i].mask)
    else:
        assert len(b) > 0  # one label per point: overlapping regions keep the first affordance


def test_restricted_unpickler_refuses_code(tmp_path: Path) -> None:
    class Evil:
        def __reduce__(self):
            return (print, ("pwned",))

    bad = tmp_path / "evil.pkl"
    bad.write_bytes(pickle.dumps([{"semantic class": "Mug", "payload": Evil()}]))
    with pytest.raises(an.UnsafePickleError, match=r"refusing to unpickle builtins\.print"):
        an.read_pickle(bad)
    os_call = tmp_path / "os.pkl"
    os_call.write_bytes(b"cos\nsystem\n(S'echo hi'\ntR.")
    with pytest.raises(an.UnsafePickleError, match=r"os\.system"):
        an.safe_load(os_call)


def test_reading_a_malformed_pickle_names_the_problem(tmp_path: Path) -> None:
    p = tmp_path / "bad.pkl"
    p.write_bytes(
        pickle.dumps([{"semantic class": "Mug", "full_shape": {"coordinate": np.zeros((4, 2))}}])
    )
    with pytest.raises(ValueError, match="'coordinate' and 'label'"):
        an.read_pickle(p)
    p.write_bytes(pickle.dumps({"not": "a list"}))
    with pytest.raises(ValueError, match="expected a list"):
        an.read_pickle(p)


def test_bad_build_config() -> None:
    with pytest.raises(ValueError, match="views"):
        BuildConfig(out="x", views=("side",))
    with pytest.raises(ValueError, match="shapes_per_category"):
        BuildConfig(out="x", shapes_per_category=0)
    with pytest.raises(ValueError, match="split_fractions"):
        BuildConfig(out="x", split_fractions=(0.5, 0.5, 0.5))


def test_affordancenet_files_are_y_up_and_read_back_z_up(dataset: Path, tmp_path: Path) -> None:
    pkl = export_split(dataset, "train", tmp_path / "train.pkl")
    raw = pickle.loads(pkl.read_bytes())
    ours = IrasDataset(dataset, "train", views=("full",))[0].points
    file_xyz = np.asarray(raw[0]["full_shape"]["coordinate"])
    # the file's y is affsim's z (up), its z is affsim's -y: +90 degrees about x undone
    assert np.array_equal(file_xyz[:, 1], ours[:, 2]) and np.array_equal(
        file_xyz[:, 2], -ours[:, 1]
    )
    assert np.array_equal(an.read_pickle(pkl)[0].full.coordinate, ours)
    assert np.array_equal(an.read_pickle(pkl, up_axis="y")[0].full.coordinate, ours)
    as_is = an.read_pickle(pkl, up_axis="z")[0].full.coordinate
    assert np.array_equal(as_is, file_xyz)
    z_file = an.write_pickle(an.read_pickle(pkl), tmp_path / "z.pkl", up_axis="z")
    assert np.array_equal(an.read_pickle(z_file, up_axis="z")[0].full.coordinate, ours)
    with pytest.raises(ValueError, match="unknown up axis 'up'; valid: 'z', 'y', 'x'"):
        an.read_pickle(pkl, up_axis="up")
    with pytest.raises(ValueError, match="unknown up axis"):
        an.write_pickle([], tmp_path / "bad.pkl", up_axis=2)


def test_up_rotations_match_the_mesh_importers() -> None:
    from affsim.importers.placement import y_up_to_z_up

    pts = np.random.default_rng(0).normal(size=(20, 3)).astype(np.float32)
    assert np.array_equal(an.to_z_up(pts, "y"), y_up_to_z_up(pts).astype(np.float32))
    for axis in an.UP_AXES:
        r = an.up_rotation(axis)
        assert np.isclose(np.linalg.det(r), 1.0) and np.allclose(r @ r.T, np.eye(3))
        assert np.array_equal(an.from_z_up(an.to_z_up(pts, axis), axis), pts)
    assert np.array_equal(an.to_z_up(pts, "x")[:, 2], pts[:, 0])


# 3D AffordanceNet's affordance list (its dataset class's order and spelling).
AFFORDANCENET_KEYS = [
    "grasp", "contain", "lift", "openable", "layable", "sittable", "support", "wrap_grasp",
    "pourable", "move", "displaY", "pushable", "pull", "listen", "wear", "press", "cut", "stab",
]  # fmt: skip


@pytest.mark.parametrize("partial", [False, True])
def test_export_loads_with_affordancenets_access_pattern(
    dataset: Path, tmp_path: Path, partial: bool
) -> None:
    # What 3D AffordanceNet's AffordNetDataset does: a plain pickle.load, the first
    # shape's "affordance" list for all shapes, then labels[aff] for each of them.
    pkl = export_split(dataset, "train", tmp_path / "train.pkl")
    with open(pkl, "rb") as f:
        temp_data = pickle.load(f)
    all_data = []
    for info in temp_data:
        clouds = info["partial"].values() if partial else [info["full_shape"]]
        all_data += [{"affordance": info["affordance"], "data_info": c} for c in clouds]
    affordance = all_data[0]["affordance"]
    assert affordance == AFFORDANCENET_KEYS
    assert {info["semantic class"] for info in temp_data} == set(CATS)  # different label sets
    for item in all_data:
        assert item["affordance"] == AFFORDANCENET_KEYS
        model_data = item["data_info"]["coordinate"].astype(np.float32)
        labels = item["data_info"]["label"]
        for aff in affordance:
            temp = labels[aff].astype(np.float32).reshape(-1, 1)
            model_data = np.concatenate((model_data, temp), axis=1)
        assert model_data.shape == (len(labels["grasp"]), 3 + 18)
    # zeros where a shape has none: a knife holds nothing, a mug cuts nothing
    knife = next(d for d in temp_data if d["semantic class"] == "Knife")
    mug = next(d for d in temp_data if d["semantic class"] == "Mug")
    assert not knife["full_shape"]["label"]["contain"].any()
    assert not mug["full_shape"]["label"]["cut"].any()
    assert mug["full_shape"]["label"]["contain"].any()
