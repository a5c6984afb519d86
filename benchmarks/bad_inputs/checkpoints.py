"""The "checkpoints" group: missing, corrupted, edited and malicious checkpoint
files given to ``load_checkpoint``, the predictor and a training resume."""

from __future__ import annotations

import json
import os
import pickle
import shutil
from collections.abc import Callable
from pathlib import Path

from affsim.benchmarks.bad_inputs.base import Case, Reduce, add_case, case, must_raise
from affsim.benchmarks.bad_inputs.fixtures import copy_fixture


def _load_ckpt(path: Path):
    from affsim.model.checkpoint import load_checkpoint

    return load_checkpoint(path)


def _predictor(path: Path):
    from affsim.model.predictor import AffordancePredictor

    return AffordancePredictor.from_checkpoint(path)


def add_cases() -> None:
    """Add the checkpoints cases to ``CASES``."""

    def edit_config(ck: Path, change: Callable[[dict], None]) -> None:
        cfg = json.loads((ck / "config.json").read_text())
        change(cfg)
        (ck / "config.json").write_text(json.dumps(cfg))

    def flip(ck: Path) -> None:
        p = ck / "model.safetensors"
        b = bytearray(p.read_bytes())
        b[-5] ^= 0x01
        p.write_bytes(bytes(b))

    def nan_weights(ck: Path) -> None:
        import torch
        from safetensors.torch import load_file, save_file

        p = ck / "model.safetensors"
        st = load_file(str(p))
        k = next(k for k, v in st.items() if v.is_floating_point() and v.numel() > 1)
        st[k] = torch.full_like(st[k], float("nan"))
        from safetensors import safe_open

        with safe_open(str(p), "pt") as f:
            meta = f.metadata()
        save_file(st, str(p), metadata=meta)
        # Keep the recorded checksum consistent, so only the NaN is wrong.
        import hashlib

        edit_config(
            ck, lambda c: c.update(weights_sha256=hashlib.sha256(p.read_bytes()).hexdigest())
        )

    def evil_train_state(ck: Path) -> None:
        (ck / "train_state.pt").write_bytes(
            pickle.dumps(Reduce(os.system, ("touch /tmp/affsim-bad-inputs-pwned",)))
        )

    edits: list[tuple[str, Callable[[Path], None], str, str]] = [
        ("folder missing", lambda ck: shutil.rmtree(ck), "checkpoint", "load"),
        ("config.json missing", lambda ck: (ck / "config.json").unlink(), "config.json", "load"),
        (
            "config.json not JSON",
            lambda ck: (ck / "config.json").write_text("{oops"),
            "config.json",
            "load",
        ),
        (
            "config.json a list",
            lambda ck: (ck / "config.json").write_text("[1]"),
            "config.json",
            "load",
        ),
        (
            "format unknown",
            lambda ck: edit_config(ck, lambda c: c.update(format="v999")),
            "format",
            "load",
        ),
        ("kind missing", lambda ck: edit_config(ck, lambda c: c.pop("kind")), "kind", "load"),
        (
            "kind unknown",
            lambda ck: edit_config(ck, lambda c: c.update(kind="gpt")),
            "kind",
            "load",
        ),
        (
            "unknown model_config field",
            lambda ck: edit_config(ck, lambda c: c["model_config"].update(wings=2)),
            "wings",
            "load",
        ),
        (
            "weights missing",
            lambda ck: (ck / "model.safetensors").unlink(),
            "model.safetensors",
            "load",
        ),
        (
            "weights truncated",
            lambda ck: (ck / "model.safetensors").write_bytes(
                (ck / "model.safetensors").read_bytes()[:1000]
            ),
            "model.safetensors|sha256",
            "load",
        ),
        ("weights one bit flipped", flip, "sha256", "load"),
        ("NaN weights", nan_weights, "NaN|finite|nan", "load"),
        (
            "affordance list changed",
            lambda ck: edit_config(ck, lambda c: c.update(affordances=["x"])),
            "affordance",
            "load",
        ),
        ("step negative", lambda ck: edit_config(ck, lambda c: c.update(step=-3)), "step", "load"),
        ("predictor on a missing folder", lambda ck: shutil.rmtree(ck), "checkpoint", "predictor"),
        ("predictor on a bit flip", flip, "sha256", "predictor"),
        ("malicious train_state.pt on resume", evil_train_state, "train_state", "resume"),
    ]
    for label, edit, match, use in edits:

        def fn(work: Path, edit=edit, use=use):
            sentinel = "/tmp/affsim-bad-inputs-pwned"
            if os.path.exists(sentinel):
                os.remove(sentinel)
            run = copy_fixture(work, "run")
            ck = run / "checkpoint"
            edit(ck)
            if use == "load":
                return must_raise(lambda: _load_ckpt(ck))
            if use == "predictor":
                return must_raise(lambda: _predictor(ck))
            from affsim.model.train import run_train
            from affsim.model.train_config import TrainConfig

            cfg = json.loads((ck / "config.json").read_text())["train_config"]
            cfg.update(out=str(run), steps=cfg["steps"] + 1)
            tc = TrainConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in cfg.items()})
            try:
                return must_raise(lambda: run_train(tc, progress=False))
            finally:
                if os.path.exists(sentinel):
                    return False, "train_state.pt ran code"  # noqa: B012

        add_case(Case(f"checkpoint: {label}", "checkpoints", fn, match))

    @case("checkpoints", "checkpoint: valid (control)")
    def _(work):
        _model, info = _load_ckpt(copy_fixture(work, "run") / "checkpoint")
        return info.step >= 1, f"kind {info.kind}, step {info.step}"
