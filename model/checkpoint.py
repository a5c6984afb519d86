"""Checkpoints: a folder with the trained weights, their config and vocabulary.

Layout of a checkpoint folder ``C``::

    config.json          format, kind, model config, training config, vocabulary,
                         step, the last validation metrics
    model.safetensors    the trained weights (for 3D-ADLLM: LoRA, <AFF> rows,
                         point encoder, projector, segmenter, <AFF> projection;
                         the frozen LLM base comes from its own files)
    train_state.pt       optimiser and schedule state for resuming (tensors only,
                         read with ``weights_only=True``); absent in releases

A checkpoint is replaced as a whole: it is written to a sibling temporary
folder and renamed into place, so an interrupted save leaves the previous one.
"""

from __future__ import annotations

import hashlib
import json
import pickle
import struct
from dataclasses import dataclass
from pathlib import Path

import torch
from safetensors.torch import load_file
from safetensors.torch import save as safetensors_bytes
from torch import nn

from affsim import vocab
from affsim.instructions import ANSWER
from affsim.io import atomic_dir, old_dir, read_json_object
from affsim.model.state import check_state

FORMAT = "affsim-checkpoint-v1"
KINDS = ("adllm", "rops", "openad", "closed_set")


@dataclass(frozen=True)
class CheckpointInfo:
    """The parsed ``config.json`` of a checkpoint."""

    path: Path
    kind: str
    model_config: dict
    train_config: dict
    step: int
    metrics: dict


class CorruptCheckpointError(ValueError):
    """A checkpoint's files disagree with each other or hold non-finite weights."""


def build_model(
    kind: str,
    model_config: dict,
    *,
    device: torch.device | str = "cpu",
    where: str = "model_config",
) -> nn.Module:
    """An untrained model of ``kind`` with the given config (weights to be loaded).

    Args:
        where: names the config in errors (a checkpoint's config.json).

    Raises:
        ValueError: an unknown kind, or fields the architecture does not have.
    """
    if kind in KINDS:
        check_model_config(kind, model_config, where=where)
    if kind == "adllm":
        from affsim.model.adllm import AdllmConfig, AffordanceLLM

        return AffordanceLLM(AdllmConfig.from_dict(model_config), device=device)
    if kind == "rops":
        from affsim.model.rops import RopsModel, SegmenterConfig

        return RopsModel(SegmenterConfig.from_dict(model_config)).to(device)
    if kind in ("openad", "closed_set"):
        from affsim.model.baselines import CLASS_TEXTS, BaselineConfig, build_baseline
        from affsim.model.rops import TEXT_DIM

        placeholder = torch.zeros(len(CLASS_TEXTS), TEXT_DIM)  # the buffer comes with the weights
        return build_baseline(BaselineConfig(**model_config), placeholder).to(device)
    raise ValueError(f"unknown model kind {kind!r}; valid: {', '.join(KINDS)}")


def model_state(model: nn.Module) -> dict[str, torch.Tensor]:
    """The weights a checkpoint stores for ``model``."""
    if hasattr(model, "trainable_state_dict"):
        return model.trainable_state_dict()
    return dict(model.state_dict())


def load_model_state(model: nn.Module, state: dict[str, torch.Tensor], *, what: str) -> None:
    """Load stored weights; a missing or unexpected key is an error."""
    if hasattr(model, "load_trainable_state_dict"):
        model.load_trainable_state_dict(state)
        return
    check_state(model.state_dict(), state, what=what)
    model.load_state_dict(state, strict=True)


def _canonical_metadata(data: bytes) -> bytes:
    """``data`` with its safetensors header's metadata keys in sorted order.

    safetensors holds the metadata in a Rust HashMap, so its key order (and the
    file's bytes and sha256) changed from one save of the same tensors to the
    next.  Sorting keeps the header's length, so no offset moves.
    """
    (n,) = struct.unpack("<Q", data[:8])
    raw = data[8 : 8 + n]
    header = json.loads(raw)
    compact = lambda d: json.dumps(d, separators=(",", ":")).encode()  # noqa: E731
    # Rewrite only a header that re-encodes byte for byte as safetensors wrote it.
    if "__metadata__" not in header or compact(header) != raw.rstrip(b" "):
        return data
    header["__metadata__"] = dict(sorted(header["__metadata__"].items()))
    new = compact(header)
    return data[:8] + new + b" " * (n - len(new)) + data[8 + n :]


def write_weights(state: dict[str, torch.Tensor], path: Path, kind: str) -> str:
    """Write the weights; returns their sha256 (recorded in config.json).

    The kind goes into the file's own metadata, so a config whose kind was
    edited no longer matches its weights.
    """
    # safetensors' save_file makes its file 0600 whatever the umask; an ordinary
    # open() gives the user's mode, so a released checkpoint is readable by others.
    data = _canonical_metadata(safetensors_bytes(state, metadata={"format": FORMAT, "kind": kind}))
    path.write_bytes(data)
    return hashlib.sha256(data).hexdigest()


def save_checkpoint(
    path: str | Path,
    model: nn.Module,
    *,
    kind: str,
    model_config: dict,
    train_config: dict,
    step: int,
    metrics: dict | None = None,
    train_state: dict | None = None,
    dtype: torch.dtype | None = None,
) -> Path:
    """Write a checkpoint folder atomically (temporary sibling, then rename).

    Args:
        dtype: cast floating weights (``torch.float16`` for releases).
    """
    if kind not in KINDS:
        raise ValueError(f"unknown model kind {kind!r}; valid: {', '.join(KINDS)}")
    path = Path(path)
    state = {}
    for k, v in model_state(model).items():
        v = v.detach().cpu()
        if dtype is not None and v.is_floating_point():
            v = v.to(dtype)
        state[k] = v.contiguous()
    with atomic_dir(path) as tmp:
        digest = write_weights(state, tmp / "model.safetensors", kind)
        if train_state is not None:
            torch.save(train_state, tmp / "train_state.pt")
        config = {
            "format": FORMAT,
            "kind": kind,
            "model_config": model_config,
            "train_config": train_config,
            "step": int(step),
            "metrics": metrics or {},
            "affordances": list(vocab.AFFORDANCES),
            "categories": list(vocab.CATEGORIES),
            "answer": ANSWER,
            "weights_sha256": digest,
        }
        (tmp / "config.json").write_text(json.dumps(config, indent=2) + "\n")
    return path


def _resolve(path: str | Path) -> Path:
    path = Path(path)
    if not (path / "config.json").exists():
        old = old_dir(path)  # a save was interrupted between atomic_dir's renames
        if (old / "config.json").exists():
            return old
        raise FileNotFoundError(
            f"no checkpoint at {path} (expected {path / 'config.json'}): train one with "
            "`affsim train ...` or pass the folder that holds config.json and model.safetensors"
        )
    return path


def read_info(path: str | Path) -> CheckpointInfo:
    """The config of a checkpoint folder, validated."""
    path = _resolve(path)
    where = path / "config.json"
    damaged = "it is damaged or was not written by affsim; restore it or retrain"
    config = read_json_object(where, damaged, CorruptCheckpointError)
    if config.get("format") != FORMAT:
        raise ValueError(f"{path} is not an affsim checkpoint (format {config.get('format')!r})")
    if config.get("affordances") != list(vocab.AFFORDANCES):
        raise ValueError(
            f"{path} was trained with another affordance vocabulary: {config.get('affordances')}"
        )
    missing = [k for k in ("kind", "model_config", "train_config", "step") if k not in config]
    if missing:
        raise ValueError(
            f"{path / 'config.json'} lacks a field ({', '.join(missing)}): it is damaged or was "
            "not written by affsim; restore it or retrain"
        )
    step = config["step"]
    if not isinstance(step, int) or isinstance(step, bool) or step < 0:
        raise CorruptCheckpointError(
            f"{where}: step must be a non-negative integer, got {step!r}: {damaged}"
        )
    return CheckpointInfo(
        path=path,
        kind=config["kind"],
        model_config=config["model_config"],
        train_config=config["train_config"],
        step=step,
        metrics=config.get("metrics", {}),
    )


def _check_weights_file(path: Path) -> None:
    """The weights are the ones config.json was written with (sha256, kind).

    Checkpoints written before these records existed carry neither and pass.
    """
    from safetensors import safe_open

    config = json.loads((path / "config.json").read_text())
    weights = path / "model.safetensors"
    expected = config.get("weights_sha256")
    if expected is not None:
        digest = hashlib.sha256(weights.read_bytes()).hexdigest()
        if digest != expected:
            raise CorruptCheckpointError(
                f"{weights} does not match its config.json (sha256 {digest[:12]}... != "
                f"{expected[:12]}...): the file was changed or damaged; restore or retrain it"
            )
    try:
        with safe_open(str(weights), framework="pt") as f:
            meta = f.metadata() or {}
    except Exception as exc:  # safetensors raises its own error types for bad headers
        raise CorruptCheckpointError(
            f"{weights} is not a readable safetensors file: {exc}"
        ) from exc
    if "kind" in meta and meta["kind"] != config.get("kind"):
        raise CorruptCheckpointError(
            f"{path / 'config.json'} says kind {config.get('kind')!r} but its weights are "
            f"{meta['kind']!r}: the config was edited; restore it"
        )


def _config_fields(cls) -> set[str]:
    import dataclasses

    return {f.name for f in dataclasses.fields(cls)}


def check_model_config(kind: str, model_config: dict, *, where: str = "model_config") -> None:
    """Refuse fields the architecture does not have (a typo or a newer format must not pass).

    Raises:
        ValueError: naming the unknown fields and the valid ones.
    """
    from affsim.model.backbones.point_bert import PointBertConfig
    from affsim.model.baselines import BaselineConfig
    from affsim.model.llm import LlmConfig
    from affsim.model.rops import SegmenterConfig

    if not isinstance(model_config, dict):
        raise ValueError(
            f"{where}: model_config must be an object, got {type(model_config).__name__}"
        )
    if kind == "adllm":
        from affsim.model.adllm import AdllmConfig

        checks = [("model_config", AdllmConfig, model_config)]
        for key, cls in (
            ("llm", LlmConfig),
            ("point_encoder", PointBertConfig),
            ("segmenter", SegmenterConfig),
        ):
            if isinstance(model_config.get(key), dict):
                checks.append((f"model_config.{key}", cls, model_config[key]))
    elif kind == "rops":
        checks = [("model_config", SegmenterConfig, model_config)]
    else:
        checks = [("model_config", BaselineConfig, model_config)]
    for name, cls, d in checks:
        valid = _config_fields(cls)
        unknown = sorted(set(d) - valid)
        if unknown:
            raise ValueError(
                f"{where}: unknown {name} fields {unknown} for a {kind} checkpoint (edited, or "
                f"written by another affsim version); valid: {', '.join(sorted(valid))}"
            )


def load_weights(model: nn.Module, path: str | Path) -> None:
    """Load a checkpoint's weights into a model built from its config (strictly).

    Weights stored in float16 (releases) are cast to the model's dtypes.
    """
    path = _resolve(path)
    _check_weights_file(path)
    device = next(iter(model_state(model).values())).device
    state = load_file(str(path / "model.safetensors"), device=str(device))
    bad = [k for k, v in state.items() if v.is_floating_point() and not bool(v.isfinite().all())]
    if bad:
        raise CorruptCheckpointError(
            f"{path / 'model.safetensors'}: {len(bad)} weight tensors hold NaN or inf "
            f"(first: {bad[0]}); the checkpoint is corrupt or training diverged: restore or retrain"
        )
    reference = model_state(model)
    state = {k: v.to(reference[k].dtype) if k in reference else v for k, v in state.items()}
    load_model_state(model, state, what=f"checkpoint {path}")


def load_checkpoint(
    path: str | Path, *, device: torch.device | str = "cpu"
) -> tuple[nn.Module, CheckpointInfo]:
    """Build the model a checkpoint describes and load its weights (strictly)."""
    info = read_info(path)
    where = str(info.path / "config.json")
    model = build_model(info.kind, info.model_config, device=device, where=where)
    load_weights(model, info.path)
    return model, info


def load_train_state(path: str | Path) -> dict | None:
    """The optimiser/schedule state of a checkpoint, or None (a release)."""
    f = _resolve(path) / "train_state.pt"
    if not f.exists():
        return None
    try:
        return torch.load(f, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as e:
        # weights_only refuses anything but tensors and plain containers: nothing ran.
        first = (str(e).strip().splitlines() or [""])[0][:200]
        raise pickle.UnpicklingError(
            f"{f} holds objects other than tensors and plain data, refused unread ({first}): "
            "restore it, or delete the run folder to start over"
        ) from None
    except (RuntimeError, EOFError, ValueError, OSError) as e:
        raise CorruptCheckpointError(
            f"{f} is not a readable training state ({type(e).__name__}: {str(e)[:200]}): "
            "the file is damaged; restore it, or delete the run folder to start over"
        ) from None


def release_checkpoint(
    src: str | Path, dst: str | Path, *, dtype: torch.dtype = torch.float16
) -> Path:
    """A release copy of a checkpoint: weights cast to ``dtype``, no resume state.

    The config is kept as it is (plus ``released_from``), so the copy loads
    with :func:`load_checkpoint` exactly as the original does.
    """
    src, dst = _resolve(src), Path(dst)
    read_info(src)  # validates the format and the vocabulary
    state = load_file(str(src / "model.safetensors"))
    state = {
        k: (v.to(dtype) if v.is_floating_point() else v).contiguous() for k, v in state.items()
    }
    config = json.loads((src / "config.json").read_text())
    config["released_from"] = str(src)
    with atomic_dir(dst) as tmp:
        config["weights_sha256"] = write_weights(state, tmp / "model.safetensors", config["kind"])
        (tmp / "config.json").write_text(json.dumps(config, indent=2) + "\n")
    return dst
