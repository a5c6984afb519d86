"""What ``LlmConfig.num_layers`` costs a training step of SmolLM2-135M.

Run: ``python -m affsim.benchmarks.llm_layers [--layers 30 15 8 4] [--threads 1 2]``.

One forward + backward of a batch of 8 x 100 tokens through ``embed`` ->
``hidden_states`` -> ``logits`` of 8 x 8 answer positions -> cross-entropy,
with LoRA r=8 on q/k/v/o (the 3D-ADLLM default), in float32: the LLM's share of
an IRAS step.  Seconds are the median of ``repeats`` after one warm-up; the
load average is recorded because on a shared 2-core machine other processes
inflate them, so read the ratios between rows of one run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import dataclass

import torch
import torch.nn.functional as F

from affsim.benchmarks.results import update_section


@dataclass(frozen=True)
class LlmLayersConfig:
    layers: tuple[int, ...] = (30, 15, 8, 4)  # decoder layers kept (30: all of SmolLM2-135M)
    threads: tuple[int, ...] = (1, 2)  # torch intra-op thread counts
    repeats: int = 3  # timed steps per setting (median reported)
    batch: int = 8  # sequences per step
    tokens: int = 100  # tokens per sequence
    answer: int = 8  # answer positions per sequence that get the LM loss
    results: bool = True  # write the RESULTS.md section

    def __post_init__(self) -> None:
        if not self.layers or min(self.layers) < 1 or self.repeats < 1 or not self.threads:
            raise ValueError(f"need layers >= 1, repeats >= 1 and threads, got {self}")
        if not 0 < self.answer < self.tokens:
            raise ValueError(f"answer must be in (0, tokens), got {self.answer}, {self.tokens}")


def step_seconds(bundle, cfg: LlmLayersConfig) -> float:
    """Median seconds of one forward + backward of the LLM's part of a step."""
    gen = torch.Generator().manual_seed(0)
    vocab = len(bundle.tokenizer)
    ids = torch.randint(0, vocab, (cfg.batch, cfg.tokens), generator=gen)
    mask = torch.ones_like(ids)
    targets = torch.randint(0, vocab, (cfg.batch * cfg.answer,), generator=gen)
    bundle.train()

    def one() -> float:
        t0 = time.perf_counter()
        hidden = bundle.hidden_states(bundle.embed(ids), mask)
        rows = hidden[:, -cfg.answer :].reshape(-1, hidden.shape[-1])
        F.cross_entropy(bundle.logits(rows).float(), targets).backward()
        return time.perf_counter() - t0

    one()
    return statistics.median(one() for _ in range(cfg.repeats))


def run(cfg: LlmLayersConfig) -> list[dict]:
    from affsim.model.llm import LlmConfig, load_llm

    rows = []
    for n in cfg.layers:
        bundle = load_llm(LlmConfig(num_layers=n))
        for t in cfg.threads:
            torch.set_num_threads(t)
            load = os.getloadavg()[0]
            s = step_seconds(bundle, cfg)
            rows.append({"layers": n, "threads": t, "seconds": s, "load": load})
            print(f"{n} layers, {t} thread(s): {s:.2f} s (load {load:.2f})", flush=True)
    if cfg.results:
        body = (
            f"One forward + backward of {cfg.batch} x {cfg.tokens} tokens through the first "
            f"K decoder layers of SmolLM2-135M-Instruct (LoRA r=8 on q/k/v/o, float32), "
            f"`lm_head` on {cfg.batch} x {cfg.answer} answer positions and the "
            f"cross-entropy; median of {cfg.repeats} after one warm-up.\n\n"
            "| decoder layers | torch threads | seconds per step | load average at start |\n"
            "|---|---|---|---|\n"
            + "".join(
                f"| {r['layers']} | {r['threads']} | {r['seconds']:.2f} | {r['load']:.2f} |\n"
                for r in rows
            )
            + "\nTime is close to linear in the number of layers plus a constant (the "
            "embedding lookup, `lm_head` on the answer rows, the loss).  On a busy machine "
            "two torch threads fight other processes for the cores and can be several "
            "times slower than one; on idle cores two threads win.\n"
        )
        layers = " ".join(map(str, cfg.layers))
        threads = " ".join(map(str, cfg.threads))
        update_section(
            "llm-layers",
            "LLM layers: what truncating SmolLM2 saves per training step",
            f"python -m affsim.benchmarks.llm_layers --layers {layers} --threads {threads}",
            body,
        )
    return rows


def main(argv=None) -> None:
    d = LlmLayersConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--layers", type=int, nargs="+", default=list(d.layers), help="K values")
    p.add_argument("--threads", type=int, nargs="+", default=list(d.threads), help="thread counts")
    p.add_argument("--repeats", type=int, default=d.repeats, help="timed steps per setting")
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    run(
        LlmLayersConfig(
            layers=tuple(a.layers),
            threads=tuple(a.threads),
            repeats=a.repeats,
            results=not a.no_results,
        )
    )


if __name__ == "__main__":
    main()
