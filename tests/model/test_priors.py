"""The informed references: whole object and the nearest-shape category prior."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from affsim import vocab
from affsim.dataset.frames import from_z_up
from affsim.dataset.reader import IrasDataset
from affsim.model.data import normalize_points as torch_normalize
from affsim.model.eval_scoring import evaluate_predictor, predict_items
from affsim.model.priors import CategoryPrior, WholeObject, chamfer, match_subset, normalize_points


@pytest.fixture(scope="module")
def data(tiny_dataset: Path) -> Path:
    return tiny_dataset  # the session's (tests/model/conftest.py): read only


def _clouds(data: Path, split: str, category: str):
    """(shape_id, view, points, labels) of every view of every shape of a split."""
    m = json.loads((data / "manifest.json").read_text())
    for sh in m["shards"]:
        if sh["split"] != split or sh["category"] != category:
            continue
        with np.load(data / sh["path"]) as z:
            for row, sid in enumerate(z["shape_ids"]):
                yield sid, "full", z["full_points"][row], z["full_labels"][row]
                for v in range(z["partial_points"].shape[1]):
                    yield (
                        sid,
                        f"partial-{v}",
                        z["partial_points"][row, v],
                        z["partial_labels"][row, v],
                    )


def test_numpy_normalisation_is_the_models() -> None:
    pts = np.random.default_rng(0).normal(size=(3, 50, 3)).astype(np.float32) * 4 + 7
    ours = normalize_points(pts)
    theirs = torch_normalize(torch.from_numpy(pts)).numpy()
    assert np.allclose(ours, theirs, atol=1e-6)
    assert np.allclose(np.linalg.norm(ours, axis=-1).max(-1), 1.0)


def test_prior_of_a_training_shape_on_itself_reproduces_its_labels(data: Path) -> None:
    prior = CategoryPrior(data)
    for cat in ("Mug", "Knife"):
        for sid, view, pts, labels in _clouds(data, "train", cat):
            moved = pts * 2.5 + np.array([1.0, -3.0, 0.5], dtype=np.float32)  # any frame
            name, dist = prior.nearest(moved, cat)[0]
            assert name == f"{sid}/{view}" and dist < 1e-4  # float error of the move only
            for a in vocab.category_affordances(cat):
                s = prior.predict_item(moved, cat, a)
                assert s.dtype == np.float32 and s.shape == (len(pts),)
                assert np.array_equal(s, labels[:, vocab.AFFORDANCE_INDEX[a]].astype(np.float32))


def test_different_affordances_give_different_masks(data: Path) -> None:
    prior = CategoryPrior(data)
    _, _, pts, _ = next(_clouds(data, "test", "Mug"))
    masks = {a: prior.predict_item(pts, "Mug", a) >= 0.5 for a in ("grasp", "contain", "pour")}
    assert not np.array_equal(masks["grasp"], masks["contain"])
    assert not np.array_equal(masks["grasp"], masks["pour"])
    assert all(m.any() for m in masks.values())


def test_prior_is_deterministic_and_batches_like_single_items(data: Path) -> None:
    clouds = [c[2] for c in _clouds(data, "test", "Knife")]  # one test knife, two views
    pts = np.stack([clouds[0], clouds[0], clouds[1]])
    cats, affs = ["Knife"] * 3, ["grasp", "cut", "stab"]
    a = CategoryPrior(data).predict_items(pts, cats, affs)
    other = CategoryPrior(data)
    b = other.predict_items(pts, cats, affs)
    again = other.predict_items(pts, cats, affs)  # the match cache changes nothing
    single = np.stack(
        [other.predict_item(p, c, f) for p, c, f in zip(pts, cats, affs, strict=True)]
    )
    assert np.array_equal(a, b) and np.array_equal(b, again) and np.array_equal(b, single)


def test_k_nearest_average_and_the_chamfer_distance(data: Path) -> None:
    _, _, pts, _ = next(_clouds(data, "test", "Mug"))
    prior = CategoryPrior(data, k=3)
    near = prior.nearest(pts, "Mug")
    assert len(near) == 3 and [d for _, d in near] == sorted(d for _, d in near)
    s = prior.predict_item(pts, "Mug", "grasp")
    assert np.allclose(s * 3, np.round(s * 3), atol=1e-5)  # a share of 3 carried masks
    assert ((s > 0) & (s < 1)).any()  # the 3 shapes disagree somewhere
    a = np.random.default_rng(1).normal(size=(40, 3))
    assert chamfer(a, a) == 0.0 and chamfer(a, a + 1.0) > 0
    assert chamfer(a, a[::-1]) == 0.0
    assert len(match_subset(2048, 256)) == 256 and list(match_subset(10, 256)) == list(range(10))


def test_up_axis_rotates_the_query(data: Path) -> None:
    sid, view, pts, labels = next(_clouds(data, "train", "Knife"))
    y_up = from_z_up(pts, "y")
    prior = CategoryPrior(data, up_axis="y")
    assert prior.nearest(y_up, "Knife")[0] == (f"{sid}/{view}", 0.0)
    col = vocab.AFFORDANCE_INDEX["grasp"]
    assert np.array_equal(
        prior.predict_item(y_up, "Knife", "grasp"), labels[:, col].astype(np.float32)
    )
    shared = CategoryPrior(data).with_up_axis("y")
    assert np.array_equal(shared.predict_item(y_up, "Knife", "grasp"), labels[:, col])


def test_prior_scores_100_on_its_own_training_items(data: Path) -> None:
    ds = IrasDataset(data, "train", views=("full", "partial"))
    res = evaluate_predictor(CategoryPrior(data), ds, progress=False)
    assert res.metrics.instance_level.miou == pytest.approx(1.0)
    assert res.metrics.class_level.miou == pytest.approx(1.0)


def test_whole_object_and_the_dispatch(data: Path) -> None:
    ds = IrasDataset(data, "test")
    res = evaluate_predictor(WholeObject(), ds, progress=False)
    assert res.metrics.instance_level.mrec == pytest.approx(1.0)
    pts = np.zeros((2, 20, 3), np.float32)
    assert WholeObject().predict_batch(pts, ["a", "b"]).tolist() == [[1.0] * 20] * 2

    class Informed:
        def predict_items(self, points, categories, affordances):
            self.seen = (categories, affordances)
            return np.zeros(points.shape[:2], np.float32)

        def predict_batch(self, points, instructions):  # never called: informed wins
            raise AssertionError

    inf = Informed()
    predict_items(inf, pts, ["q1", "q2"], ["Mug", "Knife"], ["grasp", "cut"])
    assert inf.seen == (["Mug", "Knife"], ["grasp", "cut"])


def test_bad_arguments_are_clear_errors(data: Path, tmp_path: Path) -> None:
    prior = CategoryPrior(data)
    with pytest.raises(ValueError, match=r"no 'train' shapes of Chair.*Knife, Mug"):
        prior.predict_item(np.zeros((30, 3), np.float32), "Chair", "sit")
    with pytest.raises(ValueError, match="unknown category"):
        prior.predict_item(np.zeros((30, 3), np.float32), "Spaceship", "grasp")
    with pytest.raises(ValueError, match="NaN"):
        prior.predict_item(np.full((30, 3), np.nan, np.float32), "Mug", "grasp")
    with pytest.raises(ValueError, match=r"\(B, N, 3\)"):
        prior.predict_items(np.zeros((30, 3), np.float32), ["Mug"], ["grasp"])
    with pytest.raises(ValueError, match="2 clouds but 1 categories"):
        prior.predict_items(np.zeros((2, 30, 3), np.float32), ["Mug"], ["grasp"])
    for kw, match in (
        ({"k": 0}, "k must"),
        ({"views": ("top",)}, "views"),
        ({"split": "x"}, "split"),
    ):
        with pytest.raises(ValueError, match=match):
            CategoryPrior(data, **kw)
    with pytest.raises(ValueError, match="unknown up axis 'w'"):
        CategoryPrior(data, up_axis="w")
    with pytest.raises(FileNotFoundError, match="affsim dataset build"):
        CategoryPrior(tmp_path)
