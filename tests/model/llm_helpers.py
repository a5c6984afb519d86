"""Shared helpers of the affsim.model.llm tests: prompt batches, a loss, one thread.

Imported as ``from tests.model.llm_helpers import ...``.  A test
module that imports :func:`one_thread` runs each of its tests on one thread.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import torch
import torch.nn.functional as F

from affsim.model.llm import LlmBundle


def chat_batch(bundle: LlmBundle, texts: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
    """Right-padded (B, T) ids and mask of chat prompts followed by the answer."""
    seqs = [bundle.tokenize(bundle.chat_prompt(t) + bundle.answer) for t in texts]
    width = max(len(s) for s in seqs)
    ids = torch.full((len(seqs), width), bundle.tokenizer.pad_token_id, dtype=torch.long)
    mask = torch.zeros_like(ids)
    for i, s in enumerate(seqs):
        ids[i, : len(s)] = s
        mask[i, : len(s)] = 1
    return ids, mask


def perturb_trainables(bundle: LlmBundle, seed: int = 1) -> None:
    """Makes LoRA (B starts at zero) and the <AFF> rows non-trivial, so tests see them."""
    gen = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in bundle.parameters_to_train():
            p.add_(0.1 * torch.randn(p.shape, generator=gen))


def answer_loss(bundle: LlmBundle, ids: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Next-token loss on the answer tokens only (the last 6 real positions)."""
    hidden = bundle.hidden_states(bundle.embed(ids), mask)
    lengths = mask.sum(1)
    rows, targets = [], []
    for i, n in enumerate(lengths.tolist()):
        rows.append(hidden[i, n - 7 : n - 1])
        targets.append(ids[i, n - 6 : n])
    return F.cross_entropy(bundle.logits(torch.cat(rows)), torch.cat(targets))


TEXTS = ["where do I hold the mug?", "which part cuts?"]


@pytest.fixture(autouse=True)
def one_thread() -> Iterator[None]:
    """Run on one intra-op thread: these matmuls are small, and on a busy machine
    two threads wait for each other (greedy decoding measured 5-10x slower)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
