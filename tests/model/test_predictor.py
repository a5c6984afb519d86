"""AffordancePredictor: the input frame (up axis), bad input and bad checkpoints."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest
import torch
from torch import nn

from affsim.dataset.frames import UP_AXES, from_z_up, to_z_up, up_rotation
from affsim.importers.placement import y_up_to_z_up
from affsim.model.baselines import BaselineConfig
from affsim.model.checkpoint import CheckpointInfo, build_model, save_checkpoint
from affsim.model.data import normalize_points
from affsim.model.predictor import MIN_POINTS, AffordancePredictor


class _Recorder:
    """A runtime stand-in: scores are the normalised height, and it keeps what it saw."""

    kind = "openad"

    def __init__(self) -> None:
        self.model = nn.Linear(1, 1)
        self.seen: list[torch.Tensor] = []

    def scores(self, xyz: torch.Tensor, texts: list[str]) -> torch.Tensor:
        self.seen.append(xyz.clone())
        return (xyz[..., 2] + 1) / 2


def _predictor(up_axis: str = "z") -> AffordancePredictor:
    info = CheckpointInfo(Path("fake"), "openad", {}, {}, 0, {})
    return AffordancePredictor(_Recorder(), info, model_points=0, up_axis=up_axis)


def _cloud(n: int = 64, seed: int = 0) -> np.ndarray:
    # a tall thin box: its long axis (z) is unmistakable
    rng = np.random.default_rng(seed)
    return (rng.uniform(-1, 1, size=(n, 3)) * [0.1, 0.2, 1.0]).astype(np.float32)


def test_up_rotations_are_proper_and_take_up_to_z() -> None:
    basis = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}
    for axis in UP_AXES:
        r = up_rotation(axis)
        assert np.allclose(r @ r.T, np.eye(3)) and np.isclose(np.linalg.det(r), 1.0)
        assert np.allclose(r @ basis[axis], [0, 0, 1])
    pts = _cloud()
    assert np.array_equal(to_z_up(pts, "y"), y_up_to_z_up(pts).astype(np.float32))
    for axis in UP_AXES:
        assert np.array_equal(to_z_up(from_z_up(pts, axis), axis), pts)


@pytest.mark.parametrize("axis", ["y", "x"])
def test_predictor_rotates_the_up_axis_onto_z(axis: str) -> None:
    pts = _cloud()
    z_scores = _predictor("z").predict(pts, "Where do I hold it?")
    other = _predictor(axis)
    scores = other.predict(from_z_up(pts, axis), "Where do I hold it?")
    assert np.allclose(scores, z_scores, atol=1e-6)
    expected = normalize_points(torch.from_numpy(pts)[None])
    assert torch.allclose(other.runtime.seen[0], expected, atol=1e-6)
    # reading a y-up cloud as z up is another cloud: the frame matters
    assert not np.allclose(_predictor("z").predict(from_z_up(pts, axis), "q"), z_scores)
    shared = _predictor("z").with_up_axis(axis)
    assert shared.up_axis == axis
    assert np.allclose(shared.predict(from_z_up(pts, axis), "q"), z_scores, atol=1e-6)


def test_unknown_up_axis_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"unknown up axis '-z'; valid: 'z', 'y', 'x'"):
        _predictor("-z")
    # checked before anything is loaded
    with pytest.raises(ValueError, match="unknown up axis 'Y'"):
        AffordancePredictor.from_checkpoint(tmp_path / "nothing", up_axis="Y")


@pytest.mark.parametrize(
    ("points", "match"),
    [
        (np.full((1, 64, 3), np.nan, np.float32), "NaN or inf"),
        (np.where(np.arange(64)[:, None] == 3, np.inf, _cloud())[None], r"NaN or inf \(1 points"),
        (_cloud(MIN_POINTS - 1)[None], "at least 16 points, got 15"),
        (_cloud()[None, :, :2], r"must be \(B, N, 3\).*got shape \(1, 64, 2\)"),
        (_cloud(), r"got shape \(64, 3\); for one cloud call predict"),
        (np.zeros((1, 0, 3), np.float32), "at least 16 points, got 0"),
        ([["a", "b", "c"]] * 20, "float array"),
    ],
)
def test_bad_clouds_name_the_problem(points, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        _predictor().predict_batch(points, ["Where do I hold it?"] * len(points))


def test_bad_single_clouds_and_questions() -> None:
    pred = _predictor()
    with pytest.raises(ValueError, match=r"must be \(N, 3\).*for a batch call predict_batch"):
        pred.predict(_cloud()[None], "Where do I hold it?")
    with pytest.raises(ValueError, match="at least 16 points"):
        pred.predict(_cloud(8), "Where do I hold it?")
    for q in ("", "   ", "\n\t"):
        with pytest.raises(ValueError, match="empty or whitespace"):
            pred.predict(_cloud(), q)
    with pytest.raises(ValueError, match="question 1 is empty"):
        pred.predict_batch(np.stack([_cloud(), _cloud()]), ["Where?", " "])
    with pytest.raises(ValueError, match="must be a string, got NoneType"):
        pred.predict(_cloud(), None)
    with pytest.raises(ValueError, match="got one string"):
        pred.predict_batch(np.stack([_cloud(), _cloud()]), "ab")
    with pytest.raises(ValueError, match="2 clouds but 1 instructions"):
        pred.predict_batch(np.stack([_cloud(), _cloud()]), ["Where?"])
    ok = pred.predict_batch(np.stack([_cloud(), _cloud(seed=1)]), ["Where?", "Which part?"])
    assert ok.shape == (2, 64) and ok.dtype == np.float32


@pytest.fixture()
def checkpoint(tmp_path: Path) -> Path:
    cfg = BaselineConfig(kind="openad", backbone="dgcnn", backbone_overrides={"k": 4}).to_dict()
    model = build_model("openad", cfg)
    return save_checkpoint(
        tmp_path / "openad", model, kind="openad", model_config=cfg, train_config={}, step=1
    )


def _edit(path: Path, change) -> None:
    cfg = json.loads((path / "config.json").read_text())
    change(cfg)
    (path / "config.json").write_text(json.dumps(cfg))


def test_checkpoint_of_another_kind_or_architecture(checkpoint: Path) -> None:
    _edit(
        checkpoint,
        lambda c: c.update(
            kind="closed_set", model_config=dict(c["model_config"], kind="closed_set")
        ),
    )
    with pytest.raises(ValueError, match=r"says kind 'closed_set' but its weights are 'openad'"):
        AffordancePredictor.from_checkpoint(checkpoint)
    _edit(checkpoint, lambda c: c.update(kind="rops"))
    with pytest.raises(
        ValueError, match=r"holds a 'rops' model, not an affordance predictor.*IRAS"
    ):
        AffordancePredictor.from_checkpoint(checkpoint)
    _edit(checkpoint, lambda c: c.update(kind="pointnet_seg"))
    with pytest.raises(ValueError, match=r"'pointnet_seg'.*valid kinds: adllm, openad, closed_set"):
        AffordancePredictor.from_checkpoint(checkpoint)
    _edit(checkpoint, lambda c: c.update(kind="openad", model_config={"layers": 12}))
    with pytest.raises(ValueError, match=r"unknown model_config fields \['layers'\] for a openad"):
        AffordancePredictor.from_checkpoint(checkpoint)


def test_corrupt_checkpoints(checkpoint: Path) -> None:
    good = (checkpoint / "config.json").read_text()
    (checkpoint / "config.json").write_text(good[: len(good) // 2])
    with pytest.raises(ValueError, match=r"config.json is not valid JSON.*damaged.*restore it or retrain"):
        AffordancePredictor.from_checkpoint(checkpoint)
    (checkpoint / "config.json").write_text(good)
    _edit(checkpoint, lambda c: c.pop("model_config"))
    with pytest.raises(ValueError, match=r"lacks a field.*model_config"):
        AffordancePredictor.from_checkpoint(checkpoint)
    (checkpoint / "config.json").write_text(good)
    weights = checkpoint / "model.safetensors"
    intact = weights.read_bytes()
    weights.write_bytes(intact[:100])
    with pytest.raises(ValueError, match=r"does not match its config\.json"):
        AffordancePredictor.from_checkpoint(checkpoint)
    # Without the recorded sha256 (a legacy checkpoint) truncation is still caught.
    _edit(checkpoint, lambda c: c.pop("weights_sha256"))
    with pytest.raises(ValueError, match=r"not a readable safetensors file|corrupt or truncated"):
        AffordancePredictor.from_checkpoint(checkpoint)


def test_bit_flips_nan_weights_and_edited_kinds_are_refused(checkpoint: Path) -> None:
    from affsim.model.checkpoint import CorruptCheckpointError, load_checkpoint

    weights = checkpoint / "model.safetensors"
    intact = weights.read_bytes()
    flipped = bytearray(intact)
    flipped[-5] ^= 0x10  # one bit of the last weight: still finite, still loads
    weights.write_bytes(bytes(flipped))
    with pytest.raises(CorruptCheckpointError, match="sha256"):
        load_checkpoint(checkpoint)
    # All-NaN weights with a matching record (e.g. a run that diverged).
    weights.write_bytes(intact)
    model, info = load_checkpoint(checkpoint)
    for p in model.parameters():
        p.data.fill_(float("nan"))
    nan = save_checkpoint(
        checkpoint.parent / "nan",
        model,
        kind=info.kind,
        model_config=info.model_config,
        train_config={},
        step=1,
    )
    with pytest.raises(CorruptCheckpointError, match="NaN or inf"):
        AffordancePredictor.from_checkpoint(nan)
    # Legacy checkpoints (no sha256, no kind in the weights' metadata) still load.
    _edit(checkpoint, lambda c: c.pop("weights_sha256"))
    load_checkpoint(checkpoint)
    # A missing kind is a clear error, not KeyError('kind').
    _edit(checkpoint, lambda c: c.pop("kind"))
    with pytest.raises(ValueError, match=r"lacks a field \(kind\)"):
        load_checkpoint(checkpoint)


def test_checkpoint_folders_and_files_follow_the_umask(tmp_path: Path) -> None:
    # mkdtemp's private 0700 used to survive the rename: other users could not read a release.
    from affsim.model.checkpoint import release_checkpoint

    cfg = BaselineConfig(kind="openad", backbone="dgcnn", backbone_overrides={"k": 4}).to_dict()
    old = os.umask(0o022)
    try:
        src = save_checkpoint(
            tmp_path / "run",
            build_model("openad", cfg),
            kind="openad",
            model_config=cfg,
            train_config={},
            step=1,
        )
        dst = release_checkpoint(src, tmp_path / "release")
    finally:
        os.umask(old)
    for folder in (src, dst):
        assert stat.S_IMODE(folder.stat().st_mode) == 0o755, folder
        for f in folder.iterdir():
            assert stat.S_IMODE(f.stat().st_mode) == 0o644, f
