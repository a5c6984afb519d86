"""What each training step sees: the datasets of a run and the batch of every step.

The data order of epoch ``e`` is a permutation drawn from ``(seed, e)``, the
question of each item from ``(seed, epoch, item)`` (the dataset's
``set_epoch``), and each step's subsample and augmentation from ``(seed,
step)``: a batch is a function of the config and the step alone, so a resumed
run sees the batches an uninterrupted one would.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import torch

from affsim.dataset.reader import IrasDataset, RopsDataset
from affsim.model.augment import AugmentConfig, augment_items, augment_points
from affsim.model.data import collate, subsample_index, subsample_items, take_points
from affsim.model.train_config import TrainConfig


def training_datasets(cfg: TrainConfig):
    """The (train, val) datasets of ``cfg.stage`` (the training one seeded by ``cfg.seed``)."""
    cats = cfg.categories or None
    if cfg.stage == "rops":
        train = RopsDataset(cfg.data, "train", views=cfg.views, categories=cats, rng_seed=cfg.seed)
        val = RopsDataset(cfg.data, "val", views=cfg.views, categories=cats)
    else:
        kw = {"views": cfg.views, "style": cfg.style, "categories": cats}
        train = IrasDataset(cfg.data, "train", rng_seed=cfg.seed, **kw)
        val = IrasDataset(cfg.data, "val", **kw)
    if len(train) == 0:
        raise ValueError(f"{cfg.data} has no {cfg.stage} training items for views {cfg.views}")
    return train, val


def _batch_indices(n_items: int, batch_size: int, step: int, seed: int) -> tuple[int, list[int]]:
    """(epoch, item indices) of ``step`` in the stream of per-epoch permutations."""
    out, epoch = [], None
    for flat in range(step * batch_size, (step + 1) * batch_size):
        e, i = divmod(flat, n_items)
        epoch = e if epoch is None else epoch
        out.append(int(np.random.default_rng([seed, e]).permutation(n_items)[i]))
    return int(epoch), out


def training_batch(cfg: TrainConfig, train, groups, step: int, augment: AugmentConfig):
    """(epoch, batch) of ``step``: ``batch_size`` items, or with ``groups``
    (``prompts_per_cloud > 1``) ``batch_size`` clouds with up to that many of
    their items each, which share one subsample and one augmentation."""
    rng = np.random.default_rng([cfg.seed, step])
    if groups is None:
        epoch, idx = _batch_indices(len(train), cfg.batch_size, step, cfg.seed)
        train.set_epoch(epoch)
        items = subsample_items([train[i] for i in idx], cfg.points, rng, augment.density)
        return epoch, collate(augment_items(items, augment, rng))
    epoch, gidx = _batch_indices(len(groups), cfg.batch_size, step, cfg.seed)
    train.set_epoch(epoch)
    items, cloud = [], []
    for c, g in enumerate(gidx):
        members = groups[g]
        if len(members) > cfg.prompts_per_cloud:
            members = sorted(rng.choice(members, cfg.prompts_per_cloud, replace=False).tolist())
        group = _one_cloud([train[int(i)] for i in members], cfg, rng, augment)
        items += group
        cloud += [c] * len(group)
    return epoch, collate(items, cloud)


def _one_cloud(group: list, cfg: TrainConfig, rng: np.random.Generator, augment: AugmentConfig):
    """Items of one cloud, subsampled to ``cfg.points`` and augmented alike."""
    idx = subsample_index(group[0].points, cfg.points, rng, augment.density)
    if idx is not None:
        group = [take_points(it, idx) for it in group]
    points = augment_points(group[0].points, augment, rng)
    return [replace(it, points=points) for it in group]


def dense_batch(
    cfg: TrainConfig, train, groups, step: int, augment: AugmentConfig
) -> tuple[torch.Tensor, torch.Tensor]:
    """The ``dense_clouds`` extra clouds of ``step``: normalised points (C, N, 3)
    and their labels (C, N, 18).  They come from a stream of their own (seed + 1),
    subsampled and augmented like the batch's clouds."""
    rng = np.random.default_rng([cfg.seed, step, 1])
    n = len(groups) if groups is not None else len(train)
    _, idx = _batch_indices(n, cfg.dense_clouds, step, cfg.seed + 1)
    items = [
        _one_cloud([train[int(groups[i][0] if groups is not None else i)]], cfg, rng, augment)[0]
        for i in idx
    ]
    batch = collate(items)
    return batch.points, batch.labels
