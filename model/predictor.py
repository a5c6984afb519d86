"""``AffordancePredictor``: a trained checkpoint behind the envs' Predictor protocol.

It takes clouds in any frame (world or object) with a known up axis: the cloud
is first rotated so that ``up_axis`` becomes +z (affsim's up; "y" for 3D
AffordanceNet files, see :func:`affsim.dataset.frames.up_rotation`),
then normalised (centred on its bounding-box centre, scaled into the unit
sphere).  It runs in batches without gradients and returns per-point scores in
[0, 1].  Bad input (NaN or inf, fewer than :data:`MIN_POINTS` points, a wrong
shape, an empty question) is a ``ValueError`` that names the problem.  For
3D-ADLLM it can also generate the answer text (``answer``); ``predict`` and
``predict_batch`` force the trained answer "Sure, it is <AFF>." in one batched
pass, which is what the benchmarks time and score.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from safetensors import SafetensorError

from affsim.dataset.frames import check_up_axis, up_rotation
from affsim.model.backbones.ops import farthest_point_sample, gather, knn
from affsim.model.checkpoint import (
    KINDS,
    CheckpointInfo,
    CorruptCheckpointError,
    build_model,
    load_weights,
    read_info,
)
from affsim.model.data import normalize_points
from affsim.model.runtime import TEXT_KINDS, ModelRuntime

MIN_POINTS = 16  # fewer points than this is not a cloud a model can segment
PREDICTOR_KINDS = tuple(k for k in KINDS if k != "rops")  # kinds that answer affordance questions


@dataclass(frozen=True)
class Answer:
    """One generated answer.

    Attributes:
        scores: (N,) float32 in [0, 1].
        text: the generated text ("" for models without an LLM).
        aff_generated: whether the LLM produced <AFF> itself (if not, the mask
            comes from the forced answer).
    """

    scores: np.ndarray
    text: str
    aff_generated: bool


class AffordancePredictor:
    """Scores of a trained model; implements ``affsim.envs.predictor.Predictor``.

    Args:
        runtime: the model and its text encoder.
        info: the checkpoint it came from.
        batch_size: clouds per forward pass in ``predict_batch``.
        model_points: the resolution the model runs at (default: the one it was
            trained at; 0 = every point).
        up_axis: which axis of the input clouds points up: "z" (affsim,
            default), "y" (3D AffordanceNet / ShapeNet files) or "x".  The
            cloud is rotated (det +1) so that it becomes +z before normalising.
    """

    def __init__(
        self,
        runtime: ModelRuntime,
        info: CheckpointInfo,
        *,
        batch_size: int = 8,
        model_points: int | None = None,
        up_axis: str = "z",
    ) -> None:
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        self.up_axis = check_up_axis(up_axis)
        self._rotation = up_rotation(up_axis).astype(np.float32)
        self.runtime, self.info, self.batch_size = runtime, info, batch_size
        # The resolution the model was trained at: larger clouds are reduced to
        # it by farthest-point sampling and the scores carried back to every
        # point from its nearest sampled neighbour (kNN backbones see the point
        # density they learned on).
        self.model_points = int(
            info.train_config.get("points", 0) if model_points is None else model_points
        )
        self.runtime.model.eval()
        self.device = next(runtime.model.parameters()).device

    @classmethod
    def from_checkpoint(
        cls,
        path: str | Path,
        *,
        device: str = "cpu",
        batch_size: int = 8,
        up_axis: str = "z",
    ) -> AffordancePredictor:
        """Load a checkpoint folder (see :mod:`affsim.model.checkpoint`).

        Raises:
            FileNotFoundError: no checkpoint at ``path``.
            ValueError: an unknown up axis; a config that is not valid JSON or
                lacks a field; a kind that does not answer affordance questions
                (ROPS); weights of another architecture or configuration.
        """
        check_up_axis(up_axis)  # before the (slow) load
        model, info = _load(Path(path), device)
        encoder = None
        if info.kind in TEXT_KINDS:
            from affsim.model.text_encoder import TextEncoder

            encoder = TextEncoder().to(device)
        return cls(
            ModelRuntime(info.kind, model, encoder), info, batch_size=batch_size, up_axis=up_axis
        )

    @property
    def name(self) -> str:
        return f"{self.info.kind}:{self.info.path.name}"

    def with_up_axis(self, up_axis: str) -> AffordancePredictor:
        """The same model (shared, not copied) reading clouds with another up axis."""
        return type(self)(
            self.runtime,
            self.info,
            batch_size=self.batch_size,
            model_points=self.model_points,
            up_axis=up_axis,
        )

    def _xyz(self, points: np.ndarray) -> torch.Tensor:
        p = check_points(points, batched=True)
        if self.up_axis != "z":
            p = p @ self._rotation.T
        return normalize_points(torch.from_numpy(np.ascontiguousarray(p)).to(self.device))

    def predict_batch(self, points: np.ndarray, instructions: Sequence[str]) -> np.ndarray:
        """Scores of a batch of clouds.

        Args:
            points: (B, N, 3) float clouds (any frame with the predictor's up axis).
            instructions: B non-empty questions.

        Returns:
            (B, N) float32 scores in [0, 1].

        Raises:
            ValueError: a wrong shape, NaN or inf, fewer than 16 points, an
                empty question, or not one question per cloud.
        """
        p = check_points(points, batched=True)
        if isinstance(instructions, str):
            raise ValueError(
                "instructions must be a sequence of B questions, got one string: "
                "use predict(points, question) for a single cloud"
            )
        instructions = [check_question(q, i) for i, q in enumerate(instructions)]
        if len(instructions) != len(points):
            raise ValueError(
                f"{len(points)} clouds but {len(instructions)} instructions: give one question per cloud"
            )
        out = []
        with torch.inference_mode():
            for s in range(0, len(instructions), self.batch_size):
                xyz = self._xyz(p[s : s + self.batch_size])
                out.append(
                    self._scores(xyz, instructions[s : s + self.batch_size]).float().cpu().numpy()
                )
        return np.concatenate(out).astype(np.float32) if out else np.zeros((0, 0), np.float32)

    def _reduce(self, xyz: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """(B, N, 3) -> the model's (B, M, 3) input and (B, N) nearest-sample index (or None)."""
        if not self.model_points or xyz.shape[1] <= self.model_points:
            return xyz, None
        idx = farthest_point_sample(xyz, self.model_points)
        sub = gather(xyz, idx)
        nearest = knn(xyz, sub, 1)[..., 0]
        return normalize_points(sub), nearest

    def _scores(self, xyz: torch.Tensor, texts: list[str]) -> torch.Tensor:
        sub, nearest = self._reduce(xyz)
        scores = self.runtime.scores(sub, texts)
        return scores if nearest is None else torch.gather(scores, 1, nearest)

    def predict(self, points: np.ndarray, instruction: str) -> np.ndarray:
        """(N, 3) float32 and an instruction -> (N,) float32 scores (errors as ``predict_batch``)."""
        p = check_points(points, batched=False)
        return self.predict_batch(p[None], [instruction])[0]

    def answer(self, points: np.ndarray, instruction: str, max_new_tokens: int = 16) -> Answer:
        """Generate the answer text, then the mask from its <AFF> (3D-ADLLM);
        other kinds return their scores with an empty text."""
        if self.runtime.kind != "adllm":
            return Answer(self.predict(points, instruction), "", False)
        instruction = check_question(instruction)
        sub, nearest = self._reduce(self._xyz(check_points(points, batched=False)[None]))
        logits, text, generated = self.runtime.model.answer(sub, instruction, max_new_tokens)
        scores = logits.sigmoid()[None]
        if nearest is not None:
            scores = torch.gather(scores, 1, nearest)
        return Answer(scores[0].float().cpu().numpy(), text, generated)


def check_points(points: object, *, batched: bool) -> np.ndarray:
    """``points`` as float32, or a ValueError naming what is wrong and how to fix it.

    Args:
        points: (B, N, 3) if ``batched`` else (N, 3).
    """
    want = "(B, N, 3)" if batched else "(N, 3)"
    try:
        p = np.asarray(points, dtype=np.float32)
    except (TypeError, ValueError) as e:
        raise ValueError(
            f"points must be a {want} float array, got {type(points).__name__}: {e}"
        ) from e
    if p.ndim != (3 if batched else 2) or p.shape[-1] != 3:
        hint = (
            "; for one cloud call predict(points, question)"
            if batched and p.ndim == 2
            else "; for a batch call predict_batch(points, questions)"
            if not batched and p.ndim == 3
            else ""
        )
        raise ValueError(f"points must be {want} (x, y, z per point), got shape {p.shape}{hint}")
    if p.shape[-2] < MIN_POINTS:
        raise ValueError(
            f"a cloud needs at least {MIN_POINTS} points, got {p.shape[-2]}: sample the object's "
            "surface more densely (affsim clouds have 2048-4096 points)"
        )
    bad = ~np.isfinite(p).all(-1)
    if bad.any():
        where = f" in clouds {sorted(set(np.nonzero(bad)[0].tolist()))[:8]}" if batched else ""
        raise ValueError(
            f"points contain NaN or inf ({int(bad.sum())} points{where}): drop them first "
            "(points[np.isfinite(points).all(-1)]) or fix the sensor's invalid-depth handling"
        )
    return p


def check_question(question: object, index: int | None = None) -> str:
    """A question as a non-empty string, or a ValueError naming the problem."""
    where = "" if index is None else f" {index}"
    if not isinstance(question, str):
        raise ValueError(
            f"question{where} must be a string, got {type(question).__name__}: {question!r}"
        )
    if not question.strip():
        raise ValueError(
            f"question{where} is empty or whitespace ({question!r}): ask where to act, e.g. "
            '"Where do I hold this mug?"'
        )
    return question


def _load(path: Path, device: str) -> tuple[torch.nn.Module, CheckpointInfo]:
    """:func:`affsim.model.checkpoint.load_checkpoint` with clear errors for bad folders."""
    config = path / "config.json"
    try:
        info = read_info(path)
    except json.JSONDecodeError as e:
        raise ValueError(
            f"{config} is not valid JSON ({e}): the checkpoint is corrupt; re-release or retrain it"
        ) from e
    except (KeyError, TypeError) as e:
        raise ValueError(
            f"{config} lacks a field or has one of the wrong type ({e!r}): the checkpoint "
            "is corrupt or from another tool; re-release or retrain it"
        ) from e
    if info.kind not in PREDICTOR_KINDS:
        hint = (
            "a ROPS checkpoint segments named parts, not affordances: fine-tune it on IRAS "
            "(affsim train --stage iras --init-from ...) and load that"
            if info.kind == "rops"
            else f"valid kinds: {', '.join(PREDICTOR_KINDS)}"
        )
        raise ValueError(f"{path} holds a {info.kind!r} model, not an affordance predictor: {hint}")
    if not isinstance(info.model_config, dict):
        raise ValueError(f"{config}: model_config must be an object, got {info.model_config!r}")
    try:
        model = build_model(info.kind, info.model_config, device=device, where=str(config))
    except TypeError as e:
        raise ValueError(
            f"{config}: its model_config does not describe a {info.kind!r} model ({e}); "
            "the config is corrupt or from another architecture"
        ) from e
    try:
        load_weights(model, info.path)
    except SafetensorError as e:
        raise ValueError(
            f"{info.path / 'model.safetensors'} cannot be read ({e}): the weights file is "
            "corrupt or truncated; re-release or retrain the checkpoint"
        ) from e
    except CorruptCheckpointError:
        raise  # already names the file and the fix
    except (KeyError, ValueError) as e:
        msg = e.args[0] if e.args else str(e)
        raise ValueError(
            f"{path}: the weights do not fit the {info.kind!r} architecture its config "
            f"describes: {msg}"
        ) from e
    return model, info
