"""BatchNorm whose training statistics span every rank of a distributed run.

Every point backbone (:class:`affsim.model.backbones.layers.PointNorm`, the
shared MLPs) and 3D-ADLLM's ``aff_norm`` normalise with BatchNorm1d.  In
training mode its statistics are over the batch, so a rank that holds half
of a step's batch would normalise with other numbers than one process that
holds all of it, and the runs would differ by much more than rounding.
``torch.nn.SyncBatchNorm`` shares the statistics but runs on GPUs only (it
refuses CPU tensors, torch 2.13); this does the same with collectives that
gloo has too.

Forward: each rank's (count, mean, variance), gathered and combined in
float64, normalise with them, and update the running statistics as
BatchNorm1d does (unbiased variance over the global count).  Backward: the
sums of dy and dy * x_hat, gathered and summed, so each rank's input gradient
is that of the sum of every rank's loss, as in SyncBatchNorm.  One collective
each way; the elementwise work is torch's fused BatchNorm kernels.  Eval mode
is plain BatchNorm1d (running statistics).
"""

from __future__ import annotations

import torch
import torch.distributed as tdist
import torch.nn.functional as F
from torch import nn

__all__ = ["GlobalBatchNorm1d", "share_batch_norm"]


def _gather(t: torch.Tensor, group) -> torch.Tensor:
    """(world, *t.shape): every rank's ``t``.  An all_gather, not an all_reduce:
    gloo's small all_reduce took 2 ms on 2 cores, its all_gather under 1."""
    out = [torch.empty_like(t) for _ in range(tdist.get_world_size(group))]
    tdist.all_gather(out, t.contiguous(), group=group)
    return torch.stack(out)


class _GlobalNorm(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x, weight, bias, eps, group):  # x: (M, C)
        # BatchNorm's own statistics kernel (biased variance); var_mean over
        # dim 0 took 20x as long on CPU.
        mean, var = torch.batch_norm_update_stats(x, None, None, 0.0)
        n = torch.full((1,), float(x.shape[0]), dtype=torch.float64, device=x.device)
        parts = _gather(torch.cat([n, mean.double(), var.double()]), group)  # (world, 1 + 2C)
        c = x.shape[1]
        ns, means, m2 = parts[:, :1], parts[:, 1 : 1 + c], parts[:, 1 + c :] * parts[:, :1]
        total = ns.sum()
        g_mean = (ns * means).sum(0) / total
        # Chan et al.'s pairwise update: no cancellation between E[x^2] and E[x]^2.
        g_var = (m2 + ns * (means - g_mean) ** 2).sum(0) / total
        mean, var = g_mean.to(x.dtype), g_var.to(x.dtype)
        y = F.batch_norm(x, mean, var, weight, bias, False, 0.0, eps)
        ctx.save_for_backward(x, weight, mean, var)
        ctx.n, ctx.eps, ctx.group = float(total), eps, group
        ctx.mark_non_differentiable(mean, var)
        return y, mean, var, ctx.n

    @staticmethod
    def backward(ctx, gy, _gmean, _gvar, _gn):
        x, weight, mean, var = ctx.saved_tensors
        need_x, need_w = ctx.needs_input_grad[0], ctx.needs_input_grad[1]
        # Eval-mode BatchNorm backward: gy * w * invstd, sum(gy * x_hat), sum(gy).
        gx, gw, gb = torch.ops.aten.native_batch_norm_backward(
            gy, x, weight, mean, var, None, None, False, ctx.eps, [need_x, True, True]
        )
        if need_x:
            # What the batch statistics add: -(w invstd / n)(sum dy + x_hat sum(dy x_hat)),
            # the sums over every rank's batch.
            sums = _gather(torch.stack([gb, gw]).double(), ctx.group).sum(0) / ctx.n
            invstd = torch.rsqrt(var + ctx.eps)
            scale = invstd * weight
            sum_dy, sum_dy_xhat = sums.to(gy.dtype)
            ones = torch.ones_like(var)
            # (x - mean) * a + b in one pass: eval BatchNorm with unit variance, eps 0
            gx = gx - F.batch_norm(
                x, mean, ones, scale * invstd * sum_dy_xhat, scale * sum_dy, False, 0.0, 0.0
            )
        if not need_w:
            gw = gb = None
        return gx, gw, gb, None, None


class GlobalBatchNorm1d(nn.BatchNorm1d):
    """BatchNorm1d with statistics over every rank's batch in training mode.

    Same parameters and buffers (and so the same state-dict keys) as
    BatchNorm1d; :func:`share_batch_norm` turns modules into it in place.
    Inputs (M, C) or (M, C, L), as BatchNorm1d's.
    """

    group = None  # the process group; None: the default one

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # A group of one rank too (the tests' check of the maths); eval: running statistics.
        if not (self.training and tdist.is_initialized()):
            return super().forward(x)
        flat = x if x.dim() == 2 else x.transpose(1, 2).reshape(-1, x.shape[1])
        y, mean, var, n = _GlobalNorm.apply(flat, self.weight, self.bias, self.eps, self.group)
        if self.track_running_stats:
            self._update_running(mean, var, n)
        if x.dim() == 2:
            return y
        return y.reshape(x.shape[0], x.shape[2], x.shape[1]).transpose(1, 2)

    @torch.no_grad()
    def _update_running(self, mean: torch.Tensor, var: torch.Tensor, n: float) -> None:
        self.num_batches_tracked.add_(1)
        m = self.momentum
        if m is None:  # a cumulative moving average, as BatchNorm's
            m = 1.0 / float(self.num_batches_tracked)
        unbiased = var * (n / max(n - 1.0, 1.0))
        self.running_mean.mul_(1 - m).add_(m * mean)
        self.running_var.mul_(1 - m).add_(m * unbiased)


def share_batch_norm(module: nn.Module, group=None) -> int:
    """Turn every BatchNorm1d under ``module`` into :class:`GlobalBatchNorm1d`, in place.

    In place (the class of each module changes): its parameters stay the same
    objects, so optimiser groups built before or after hold the same tensors,
    and the state-dict keys do not change.

    Returns:
        How many modules were turned.

    Raises:
        ValueError: a BatchNorm of another dimension, a SyncBatchNorm, or
            one without weight and bias (none is used by the models here).
    """
    count = 0
    for name, m in module.named_modules():
        if type(m) is nn.BatchNorm1d and not m.affine:
            raise ValueError(f"{name} is a BatchNorm1d without weight and bias; not shared")
        if type(m) is nn.BatchNorm1d:
            m.__class__ = GlobalBatchNorm1d
            m.group = group
            count += 1
        elif isinstance(m, nn.BatchNorm2d | nn.BatchNorm3d | nn.SyncBatchNorm):
            raise ValueError(f"{name} is a {type(m).__name__}; only BatchNorm1d is shared")
    return count
