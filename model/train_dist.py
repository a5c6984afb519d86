"""``affsim train`` under ``torchrun``: DistributedDataParallel over a split of each step's batch.

``torchrun --nproc-per-node N -m affsim.cli train ...`` (or ``torchrun
--nproc-per-node N $(which affsim) train ...``) starts N processes; each finds
``WORLD_SIZE`` > 1 in its environment and joins one process group (gloo on
CPU, nccl when the device is cuda, one GPU per ``LOCAL_RANK``).  Without
``WORLD_SIZE`` (or with 1) nothing here runs and a run is the one process it
always was, bit for bit.

What each rank does in a step:

- builds the whole step's batch, as one process would (:func:`training_batch`
  draws every item's subsample and augmentation from one generator in item
  order, so building only a share would draw other numbers), and keeps its
  contiguous share (:func:`shard_batch`): ``batch_size / N`` items, or with
  ``prompts_per_cloud > 1`` ``batch_size / N`` clouds with all their items.
  The union of the shares is the one-process batch.  Building is a small part
  of a step (the benchmark ``affsim.benchmarks.ddp`` measures both).
- runs the loss through DDP (:class:`DistStep`) and weighs each term by the
  rank's share of what it averages over (items, clouds, or the labels present
  in the clouds: :class:`affsim.model.runtime.LossTerm`), the counts summed
  over ranks.  DDP's mean of the ranks' gradients is then the gradient of the
  one-process loss, and the logged terms are the one-process terms.
- normalises with BatchNorm statistics over the whole step's batch
  (:mod:`affsim.model.dist_norm`): every point backbone and ``aff_norm`` is
  BatchNorm in training mode, and half a batch's statistics are other numbers.

Exactness, N processes against one with the same global batch:

- rops, openad and closed_set: equal up to float rounding (other matmul
  shapes, other summation orders).  ``tests/model/test_train_ddp.py`` holds
  a tiny ROPS run's logged terms to 1e-5 (relative) and its checkpoint to
  1e-5 but for a few weights: the Point Transformer has biases just before a
  BatchNorm, whose exact gradient is 0, and Adam steps by ~lr on a gradient
  of rounding noise.  Over tens of steps rounding differences grow as they do
  between two thread counts of one process (``affsim.benchmarks.ddp``).
- adllm: not bit-comparable.  LoRA dropout (0.05, not a TrainConfig field)
  draws its masks from the torch RNG over the rank's shard, so the masks
  differ from the one-process ones (a tiny run's logged loss, ~17, by 1e-3;
  by 1e-5 with the dropout patched to 0).  Each rank seeds it from (seed,
  step, rank), so a run of N processes is still exactly reproducible and
  resumable at N.  A point encoder with ``dropout > 0`` would differ alike.
- BatchNorm running statistics are those of the whole batch (synced), so
  evaluation-mode outputs agree too.

Resuming with another world size is allowed: the batch of a step, the loss
and the optimiser state do not depend on it, so the run goes on as it would
have (up to the rounding above; adllm's dropout masks change).  Metric rows
of a run of N > 1 processes carry ``world_size``.

Only rank 0 writes (checkpoint, metrics.jsonl, plots), shows the bar and
validates; the others wait and receive the result (:meth:`Dist.on_rank0`).
Every rank loads the same checkpoint to resume.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import torch
import torch.distributed as tdist
from torch import nn

from affsim.model.data import Batch
from affsim.model.dist_norm import share_batch_norm
from affsim.model.runtime import LossTerm, LossWeights, ModelRuntime
from affsim.model.train_config import TrainConfig

__all__ = ["Dist", "DistStep", "check_shares", "shard_batch", "shard_clouds", "start"]

T = TypeVar("T")


@dataclass
class Dist:
    """This process's place in the run (one process: world 1, rank 0)."""

    world: int = 1
    rank: int = 0
    local_rank: int = 0
    local_world: int = 1
    owns_group: bool = False  # this run started the process group (and ends it)
    norm_group: Any = None  # BatchNorm's own group: its collectives never wait on DDP's

    @property
    def active(self) -> bool:
        return self.world > 1

    def device(self, cfg: TrainConfig) -> torch.device:
        """The run's device: ``cfg.device``, on cuda the GPU of ``LOCAL_RANK``."""
        device = torch.device(cfg.device)
        if self.active and device.type == "cuda":
            return torch.device("cuda", self.local_rank)
        return device

    def barrier(self) -> None:
        if self.active:
            tdist.barrier()

    def on_rank0(self, fn: Callable[..., T], *args) -> T:
        """``fn(*args)`` on rank 0; every rank returns its result or raises its error."""
        if not self.active:
            return fn(*args)
        box: list = [None]
        err = None
        if self.rank == 0:
            try:
                box = [(True, fn(*args))]
            except Exception as e:  # raised everywhere below, not lost on rank 0
                err, box = e, [(False, e)]
        tdist.broadcast_object_list(box, src=0)
        ok, value = box[0]
        if not ok:
            raise err if err is not None else value
        return value

    def close(self) -> None:
        if self.owns_group and tdist.is_initialized():
            tdist.destroy_process_group()


def start(cfg: TrainConfig) -> Dist:
    """Join the process group torchrun describes (``WORLD_SIZE`` > 1), else one process.

    Also sets this process's torch threads: ``cfg.threads``, or the cores
    shared out among the node's processes (torchrun itself sets 1).
    """
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return Dist()
    check_shares(cfg, world)
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    local_world = int(os.environ.get("LOCAL_WORLD_SIZE", str(world)))
    cuda = torch.device(cfg.device).type == "cuda"
    if cuda:
        torch.cuda.set_device(local_rank)
    owns = not tdist.is_initialized()
    if owns:
        tdist.init_process_group("nccl" if cuda else "gloo")
    if tdist.get_world_size() != world:
        raise ValueError(
            f"WORLD_SIZE is {world} but the process group has {tdist.get_world_size()}"
        )
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    torch.set_num_threads(cfg.threads or max(1, (cores or 1) // local_world))
    return Dist(
        world=world,
        rank=tdist.get_rank(),
        local_rank=local_rank,
        local_world=local_world,
        owns_group=owns,
        norm_group=tdist.new_group(),
    )


def check_shares(cfg: TrainConfig, world: int) -> None:
    """Refuse a batch that ``world`` processes cannot share equally."""
    unit = "clouds" if cfg.prompts_per_cloud > 1 else "items"
    for name, n, flag in (
        ("batch_size", cfg.batch_size, "--batch-size"),
        ("dense_clouds", cfg.dense_clouds, "--dense-clouds"),
    ):
        if n % world:
            what = unit if name == "batch_size" else "clouds"
            raise ValueError(
                f"{name} {n} cannot be split among {world} processes: each takes an equal "
                f"share of a step's {what}. Pass a {flag} that is a multiple of {world}, or "
                f"a torchrun --nproc-per-node that divides {n}"
            )


def _share(n: int, rank: int, world: int) -> slice:
    if n % world:
        raise ValueError(f"{n} cannot be split into {world} equal shares")
    per = n // world
    return slice(rank * per, (rank + 1) * per)


def shard_batch(batch: Batch, rank: int, world: int) -> Batch:
    """Rank ``rank``'s contiguous share of ``batch``: items, or clouds with their items.

    The shares of ranks 0..world-1, in order, concatenate to ``batch``.
    """
    if batch.cloud is None:
        s = _share(len(batch), rank, world)
        cloud = None
    else:
        c = _share(int(batch.cloud.max()) + 1, rank, world)
        inside = ((batch.cloud >= c.start) & (batch.cloud < c.stop)).nonzero().flatten()
        s = slice(int(inside.min()), int(inside.max()) + 1)  # a cloud's items are contiguous
        cloud = batch.cloud[s] - c.start
    return Batch(
        points=batch.points[s],
        mask=batch.mask[s],
        soft=batch.soft[s],
        labels=batch.labels[s],
        affordance=batch.affordance[s],
        texts=batch.texts[s],
        answers=batch.answers[s],
        categories=batch.categories[s],
        cloud=cloud,
    )


def shard_clouds(
    points: torch.Tensor, labels: torch.Tensor, rank: int, world: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Rank ``rank``'s share of the dense clouds (C, N, 3) and labels (C, N, 18)."""
    s = _share(points.shape[0], rank, world)
    return points[s], labels[s]


class _StepLoss(nn.Module):
    """A step's loss terms as one module's forward, so that DDP sees the whole pass."""

    def __init__(
        self,
        runtime: ModelRuntime,
        weights: torch.Tensor | None,
        loss_w: LossWeights,
        dense_weight: float,
    ) -> None:
        super().__init__()
        self.model = runtime.model  # the parameters DDP syncs
        self.runtime, self.weights, self.loss_w = runtime, weights, loss_w
        self.dense_weight = dense_weight

    def forward(self, batch: Batch | None, dense: tuple | None) -> list[tuple]:
        """[(name, value, count)] of :class:`LossTerm` s: tuples, which DDP's
        output hooks look into (a dataclass would hide its tensors from them)."""
        terms: list[LossTerm] = []
        if batch is not None:
            terms += self.runtime.loss_terms(batch, self.weights, self.loss_w, split=True)
        if dense is not None:
            terms += [
                LossTerm(t.name, self.dense_weight * t.value, t.count)
                for t in self.runtime.dense_loss_terms(*dense)
            ]
        return [(t.name, t.value, t.count) for t in terms]


class DistStep:
    """The loss of one step under DDP: what to backpropagate and the logged terms.

    Builds on the runtime's model after turning its BatchNorms global
    (:func:`affsim.model.dist_norm.share_batch_norm`, in place: the
    parameters, the optimiser's groups and the state-dict keys stay).
    """

    def __init__(
        self,
        dist: Dist,
        runtime: ModelRuntime,
        weights: torch.Tensor | None,
        loss_w: LossWeights,
        dense_weight: float,
    ) -> None:
        from torch.nn.parallel import DistributedDataParallel

        share_batch_norm(runtime.model, dist.norm_group)
        self.world = dist.world
        # static_graph: every step of a run uses the same parameters, but not
        # every run all of them (dense_only leaves the LLM's alone); DDP finds
        # the unused ones in the first step instead of searching every step.
        # No buffer sync in forward: the buffers are equal on every rank
        # (BatchNorm's running statistics are updated from the global ones).
        self.ddp = DistributedDataParallel(
            _StepLoss(runtime, weights, loss_w, dense_weight),
            static_graph=True,
            forward_sync_buffers=False,
        )

    def __call__(
        self, batch: Batch | None, dense: tuple[torch.Tensor, torch.Tensor] | None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        """(loss to backpropagate, {"loss": global loss, term: global value}).

        ``batch`` and ``dense`` are this rank's shares (None: not in this run).
        """
        terms = [LossTerm(*t) for t in self.ddp(batch, dense)]
        device = terms[0].value.device
        counts = torch.tensor([float(t.count) for t in terms], dtype=torch.float64, device=device)
        tdist.all_reduce(counts)
        # A term is a mean over its count; its part of the global mean is
        # value * local count / global count (0 where a rank has none).
        parts = [
            t.value * (float(t.count) / max(float(n), 1.0))
            for t, n in zip(terms, counts.tolist(), strict=True)
        ]
        shown = torch.stack([p.detach().double() for p in parts])
        tdist.all_reduce(shown)
        logged: dict[str, float] = {"loss": float(shown.sum())}
        for t, v in zip(terms, shown.tolist(), strict=True):
            logged[t.name] = logged.get(t.name, 0.0) + v
        # DDP averages the ranks' gradients: times world, the mean is the sum of parts.
        return sum(parts) * self.world, logged
