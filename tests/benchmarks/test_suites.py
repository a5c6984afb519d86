"""The segmentation and task suites' plumbing, with the chance-level predictor."""

from __future__ import annotations

import dataclasses
import importlib.util
import json

import numpy as np
import pytest

from affsim import instructions, vocab
from affsim.benchmarks import real_shapes, references, segmentation, tasks
from affsim.dataset.build import BuildConfig, build
from affsim.dataset.reader import IrasDataset
from affsim.model.priors import CategoryPrior, WholeObject
from affsim.model.reference import RandomPredictor


class Truth:
    """An informed predictor that answers with the true region (of the asked affordance)."""

    def __init__(self, regions: dict[tuple[bytes, str], np.ndarray]) -> None:
        self.regions = regions

    def predict_items(self, points, categories, affordances):
        return np.stack(
            [
                self.regions[(np.ascontiguousarray(p).tobytes(), a)].astype(np.float32)
                for p, a in zip(points, affordances, strict=True)
            ]
        )


class Deaf:
    """Ignores the question: a fixed half of every cloud."""

    def predict_batch(self, points, instructions):
        s = np.zeros(points.shape[:2], np.float32)
        s[:, ::2] = 1.0
        return s


def test_markdown_tables_have_the_paper_columns() -> None:
    row = dict.fromkeys(segmentation.COLUMNS, 0.5) | {"items": 3}
    md = segmentation.to_markdown({"tables": {"closed-set, full view": {"Random": row}}})
    assert (
        "| Method | mIoU^c | Acc^c | mAcc^c | mIoU^i | mAcc^i | mPrec^i | mRec^i | mAP50^i |" in md
    )
    assert "| Random | 50.00 |" in md
    doc = {
        "episodes": 2,
        "instruction_split": "paraphrase",
        "envs": {
            "affsim/Touch-v0": {
                "Oracle": {
                    "success_rate": 1.0,
                    "ci95": [0.3, 1.0],
                    "successes": 2,
                    "episodes": 2,
                    "per_category": {"Mug": {"successes": 2, "episodes": 2}},
                    "ratio_to_oracle": 1.0,
                },
            }
        },
    }
    md = tasks.to_markdown(doc)
    assert "| Oracle | 100.0% (2/2) | 30.0-100.0 | 1.00 |" in md and "| Mug | 2/2 |" in md


def test_subset_is_evenly_spread() -> None:
    items = list(range(100))
    assert segmentation.subset(items, 5) == [0, 25, 50, 74, 99]


@pytest.fixture(scope="module")
def eval_data(tmp_path_factory):
    out = tmp_path_factory.mktemp("suite_ds")
    build(
        BuildConfig(
            out=str(out),
            shapes_per_category=2,
            categories=("Mug", "Knife"),
            n_points=256,
            n_views=1,
            split_fractions=(0.5, 0.0, 0.5),
        ),
        progress=False,
    )
    return out


def test_swap_plan_and_question_sensitivity(eval_data) -> None:
    items = list(IrasDataset(eval_data, "test", views=("full", "partial")))
    plan = segmentation.swap_plan(items, "closed", "both")
    assert plan and len({i for i, _, _ in plan}) == len(plan)
    for i, other, question in plan:
        it = items[i]
        assert other != it.affordance and other in vocab.category_affordances(it.category)
        assert it.labels[:, vocab.AFFORDANCE_INDEX[other]].sum() > 0
        assert question in instructions.instructions(it.category, other, "closed", "both")
    assert plan == segmentation.swap_plan(items, "closed", "both")  # deterministic
    scores = np.stack([Deaf().predict_batch(it.points[None], ["q"])[0] for it in items])
    deaf = segmentation.sensitivity(Deaf(), items, scores, plan)
    assert deaf["overlap"] == 1.0 and deaf["swapped_miou_i"] == deaf["miou_i"]
    truth = segmentation.truth_sensitivity(items, plan)
    regions = {
        (np.ascontiguousarray(it.points).tobytes(), a): it.labels[:, vocab.AFFORDANCE_INDEX[a]]
        for it in items
        for a in vocab.category_affordances(it.category)
    }
    own = np.stack([it.mask for it in items]).astype(np.float32)
    perfect = segmentation.sensitivity(Truth(regions), items, own, plan)
    assert perfect["miou_i"] == 1.0
    assert perfect["overlap"] == pytest.approx(truth["overlap_gt"])
    assert truth["overlap"] == pytest.approx(truth["overlap_gt"])
    assert perfect["swapped_miou_i"] == pytest.approx(truth["swapped_miou_i"])
    assert truth["swapped_miou_i"] < 0.5 and truth["miou_i"] == 1.0
    md = "\n".join(segmentation.sensitivity_markdown({"Ground truth": truth, "Deaf": deaf}))
    assert "| Deaf | 100.00 |" in md


def test_lost_above_chance() -> None:
    row = {"miou_c": 0.8, "swapped_miou_c": 0.5}
    assert segmentation.lost_above_chance(row, {"miou_c": 0.2}) == pytest.approx(0.5)
    assert np.isnan(segmentation.lost_above_chance(row, {"miou_c": 0.9}))
    assert np.isnan(segmentation.lost_above_chance(row, None))


@pytest.mark.slow
@pytest.mark.subprocess
def test_prior_data_default_is_the_recorded_training_data(eval_data, tmp_path) -> None:
    ckpt = tmp_path / "checkpoints"
    (ckpt / "adllm").mkdir(parents=True)
    (ckpt / "adllm" / "config.json").write_text(
        json.dumps({"train_config": {"data": str(eval_data)}})
    )
    assert references.recorded_training_data(ckpt) == eval_data
    assert references.default_prior_data(("Mug",), checkpoints=ckpt) == eval_data
    # a category it lacks: a small seed-0 build with every shape in its train split
    built = references.default_prior_data(
        ("Mug", "Chair"), checkpoints=ckpt, shapes_per_category=1, root=tmp_path / "data"
    )
    assert built.parent == tmp_path / "data" and built.name.startswith("prior-seed0-1x2-")
    m = json.loads((built / "manifest.json").read_text())
    assert m["seed"] == 0 and m["shapes_per_split"] == {"train": 2, "val": 0, "test": 0}
    assert CategoryPrior(built).categories == ("Chair", "Mug")
    again = references.default_prior_data(
        ("Chair", "Mug"), checkpoints=ckpt, shapes_per_category=1, root=tmp_path / "data"
    )
    assert again == built
    assert references.recorded_training_data(tmp_path / "none") is None


@pytest.mark.slow
@pytest.mark.subprocess  # the workers=2 run
def test_task_suite_reports_the_informed_references(eval_data, tmp_path) -> None:
    cfg = tasks.TasksConfig(
        episodes=2,
        out=str(tmp_path / "tasks"),
        env_kwargs=(("n_points", 512), ("n_cameras", 1)),
        results=False,
        prior_data=str(eval_data),
        categories=("Mug", "Knife"),
        checkpoints=str(tmp_path / "no-checkpoints"),  # no model rows: references only
    )
    doc = tasks.run(cfg)
    assert doc["prior_data"] == str(eval_data)
    # Mug and Knife have no articulated task: Open-v0 and Push-v0 are left out
    assert list(doc["envs"]) == list(tasks.RIGID_ENV_IDS)
    for env_id in tasks.RIGID_ENV_IDS:
        rows = doc["envs"][env_id]
        assert list(rows) == ["Random", "Oracle", "Whole object", "Category prior"]
        assert [r["informed"] for r in rows.values()] == [False, False, True, True]
        oracle = rows["Oracle"]["success_rate"]
        for r in rows.values():
            assert r["episodes"] == 2 and set(r["per_category"]) <= {"Mug", "Knife"}
            want = r["success_rate"] / oracle if oracle else None
            assert r["ratio_to_oracle"] == (pytest.approx(want) if oracle else None)
        prior = json.loads(
            (tmp_path / "tasks" / f"{env_id.split('/')[-1]}_Category prior.json").read_text()
        )
        assert prior["predictor"] == "affsim.benchmarks.references:category_prior"
        assert prior["predictor_kwargs"] == {"data": str(eval_data)}
    # two workers plan (the references score here, in one batch): the same results
    two = tasks.run(dataclasses.replace(cfg, workers=2, out=str(tmp_path / "tasks-2")))
    assert two["envs"] == doc["envs"]
    # on Ray (one session for the suite; each worker loads the references itself)
    if importlib.util.find_spec("ray") is not None:
        ray_doc = tasks.run(
            dataclasses.replace(cfg, workers=2, backend="ray", out=str(tmp_path / "tasks-ray"))
        )
        assert ray_doc["envs"] == doc["envs"]
    md = tasks.to_markdown(doc)
    assert "| Whole object |" in md and "| Category prior |" in md
    assert "Whole object and Category prior are informed references" in md
    assert "told each episode's true category and asked affordance" in md


def _write_real(folder, name, category, points, regions):
    labels = np.zeros((len(points), 18), bool)
    for a, m in regions.items():
        labels[:, vocab.AFFORDANCE_INDEX[a]] = m
    np.savez(
        folder / f"{name}.npz",
        xyz=points.astype(np.float32),
        labels=labels,
        annotated=np.array(list(regions)),
        category=np.array(category),
        shape_id=np.array(name),
        source=np.array("test"),
    )


def test_real_shape_suite_on_a_tiny_folder(tmp_path) -> None:
    rng = np.random.default_rng(0)
    folder = tmp_path / "real"
    folder.mkdir()
    pts = rng.normal(size=(64, 3))
    half = pts[:, 1] > 0  # y up: the top half
    _write_real(folder, "knife_a", "Knife", pts, {"grasp": half})
    _write_real(folder, "mug_a", "Mug", pts + 1, {"grasp": ~half, "pour": half})
    shapes = real_shapes.load_shapes(folder)
    assert [s.name for s in shapes] == ["knife_a", "mug_a"]
    assert shapes[1].annotated == ("grasp", "pour")  # vocab order
    regions = {
        (np.ascontiguousarray(s.points).tobytes(), a): s.labels[:, vocab.AFFORDANCE_INDEX[a]]
        for s in shapes
        for a in s.annotated
    }
    preds = {"Truth": Truth(regions), "Whole object": WholeObject(), "Random": RandomPredictor(0)}
    res = real_shapes.run(
        real_shapes.RealConfig(
            folder=str(folder), questions_per_pair=3, out=str(tmp_path / "out"), results=False
        ),
        predictors=preds,
        progress=False,
    )
    assert len(res["pairs"]) == 3 and all(p["questions"] == 3 for p in res["pairs"])
    s = res["summary"]
    assert s["Truth"]["mean_iou"] == 1.0 and s["Truth"]["knife_grasp_pairs"] == 1
    whole = np.mean([half.mean(), (~half).mean(), half.mean()])
    assert s["Whole object"]["mean_iou"] == pytest.approx(whole)
    assert s["Whole object"]["knife_grasp_iou"] == pytest.approx(half.mean())
    assert 0.1 < s["Random"]["mean_iou"] < 0.5
    md = real_shapes.to_markdown(res)
    assert "| Truth | 100.0 | 100.0 | 100.0 |" in md and "| knife_a | grasp | " in md
    assert (tmp_path / "out" / "real_shapes.json").exists()


def test_real_shape_questions_and_bad_files(tmp_path) -> None:
    qs = real_shapes.pair_questions("Knife", "grasp")
    pool = set(instructions.instructions("Knife", "grasp", "open", "both")) | set(
        instructions.instructions("Knife", "grasp", "paraphrase", "both")
    )
    assert set(qs) == pool and len(qs) == len(pool)
    assert not set(qs) & set(instructions.instructions("Knife", "grasp", "train", "both"))
    few = real_shapes.pair_questions("Knife", "grasp", 4)
    assert len(few) == 4 and set(few) <= pool
    np.savez(
        tmp_path / "bad.npz",
        xyz=np.zeros((5, 2)),
        labels=np.zeros((5, 18), bool),
        annotated=np.array(["grasp"]),
        category=np.array("Knife"),
    )
    with pytest.raises(ValueError, match=r"xyz must be finite \(N, 3\)"):
        real_shapes.load_shape(tmp_path / "bad.npz")
    np.savez(tmp_path / "bad.npz", xyz=np.zeros((5, 3)))
    with pytest.raises(ValueError, match="missing keys"):
        real_shapes.load_shape(tmp_path / "bad.npz")
    with pytest.raises(FileNotFoundError, match=r"no \*\.npz"):
        real_shapes.load_shapes(tmp_path / "empty")


@pytest.mark.skipif(not real_shapes.REAL_DIR.is_dir(), reason="the real shapes are not here")
def test_the_shared_real_shapes_load_as_documented() -> None:
    shapes = real_shapes.load_shapes(real_shapes.REAL_DIR)
    pairs = [(s.name, a) for s in shapes for a in s.annotated]
    assert len(shapes) == 11 and len(pairs) == 18
    knife = next(s for s in shapes if s.name == "knife_1be1aa66")
    assert knife.labels[:, vocab.AFFORDANCE_INDEX["grasp"]].sum() == 700  # as its README says
