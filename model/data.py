"""From dataset items to torch batches: normalisation, collation, class weights.

The model normalises points itself (ARCHITECTURE.md): callers pass world or
object coordinates, and :func:`normalize_points` centres each cloud on its
bounding-box centre and scales it into the unit sphere.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import torch

from affsim import vocab
from affsim.dataset.reader import IrasItem, RopsItem

NO_AFFORDANCE = -1  # affordance index of a ROPS item (a part, not an affordance)


def normalize_points(points: torch.Tensor) -> torch.Tensor:
    """Centre each cloud and scale it into the unit sphere.

    Args:
        points: (B, N, 3) float.

    Returns:
        (B, N, 3) float, the same dtype and device.
    """
    if points.ndim != 3 or points.shape[-1] != 3:
        raise ValueError(f"points must be (B, N, 3), got {tuple(points.shape)}")
    centre = (points.amax(dim=1, keepdim=True) + points.amin(dim=1, keepdim=True)) / 2
    centred = points - centre
    radius = centred.norm(dim=-1).amax(dim=1, keepdim=True).clamp_min(1e-9)
    return centred / radius[..., None]


@dataclass(frozen=True, eq=False)
class Batch:
    """A collated batch of IRAS or ROPS items.

    Attributes:
        points: (B, N, 3) float32, normalised.
        mask: (B, N) float32 ground-truth region of the asked affordance (or part).
        soft: (B, N) float32 soft ground truth (equal to ``mask`` for ROPS).
        labels: (B, N, 18) float32 every affordance of every point (zeros for
            ROPS items read without labels).
        affordance: (B,) long vocab index of the asked affordance, -1 for ROPS.
        texts: B questions (IRAS) or referring expressions (ROPS).
        answers: B target answers ("Sure, it is <AFF>."; "" for ROPS).
        categories: B category names.
        cloud: (B,) long index of each item's cloud among the batch's distinct
            clouds (several prompts on one cloud), or None when every item has
            a cloud of its own.
    """

    points: torch.Tensor
    mask: torch.Tensor
    soft: torch.Tensor
    labels: torch.Tensor
    affordance: torch.Tensor
    texts: list[str]
    answers: list[str]
    categories: list[str]
    cloud: torch.Tensor | None = None

    def to(self, device: torch.device | str) -> Batch:
        """The batch with its tensors on ``device``."""
        move = {
            k: getattr(self, k).to(device)
            for k in ("points", "mask", "soft", "labels", "affordance")
        }
        cloud = None if self.cloud is None else self.cloud.to(device)
        return Batch(
            **move,
            texts=self.texts,
            answers=self.answers,
            categories=self.categories,
            cloud=cloud,
        )

    def first_of_clouds(self) -> torch.Tensor:
        """(C,) long: the first item of each distinct cloud (all items if ``cloud`` is None)."""
        if self.cloud is None:
            return torch.arange(len(self), device=self.points.device)
        c = self.cloud
        first = torch.full((int(c.max()) + 1,), len(c), dtype=torch.long, device=c.device)
        first.scatter_reduce_(0, c, torch.arange(len(c), device=c.device), reduce="amin")
        return first

    def __len__(self) -> int:
        return len(self.texts)


def collate(items: Sequence[IrasItem | RopsItem], cloud: Sequence[int] | None = None) -> Batch:
    """Stack items (all IRAS or all ROPS, the same N) into a :class:`Batch`.

    Args:
        cloud: per item, the index of its cloud among the distinct clouds
            (items of one cloud must hold the same points); see ``Batch.cloud``.
    """
    if not items:
        raise ValueError("cannot collate an empty list of items")
    sizes = {len(it.points) for it in items}
    if len(sizes) != 1:
        raise ValueError(f"items have different point counts {sorted(sizes)}; resample to one N")
    points = normalize_points(torch.from_numpy(np.stack([it.points for it in items])).float())
    mask = torch.from_numpy(np.stack([it.mask for it in items])).float()
    if isinstance(items[0], IrasItem):
        soft = torch.from_numpy(np.stack([it.soft for it in items])).float()
        labels = torch.from_numpy(np.stack([it.labels for it in items])).float()
        affordance = torch.tensor([vocab.AFFORDANCE_INDEX[it.affordance] for it in items])
        texts = [it.question for it in items]
        answers = [it.answer for it in items]
    else:
        soft = mask.clone()
        if all(it.labels is not None for it in items):
            labels = torch.from_numpy(np.stack([it.labels for it in items])).float()
        else:
            labels = torch.zeros(*mask.shape, vocab.NUM_AFFORDANCES)
        affordance = torch.full((len(items),), NO_AFFORDANCE, dtype=torch.long)
        texts = [it.expression for it in items]
        answers = ["" for _ in items]
    clouds = None if cloud is None else torch.as_tensor(list(cloud), dtype=torch.long)
    return Batch(
        points,
        mask,
        soft,
        labels,
        affordance,
        texts,
        answers,
        [it.category for it in items],
        cloud=clouds,
    )


def count_region_points(items: Iterable[IrasItem]) -> np.ndarray:
    """Ground-truth points per affordance over IRAS items, background first.

    Returns:
        (19,) int64: ``[c_0 background, c_1 .. c_18 affordances in vocab order]``.
        Background counts the points outside the asked region of each item.
    """
    counts = np.zeros(vocab.NUM_AFFORDANCES + 1, dtype=np.int64)
    for it in items:
        inside = int(it.mask.sum())
        counts[1 + vocab.AFFORDANCE_INDEX[it.affordance]] += inside
        counts[0] += len(it.mask) - inside
    return counts


def unbalanced_factors(counts: np.ndarray) -> np.ndarray:
    """3D-AffordanceLLM's per-affordance weights ``w_a = (max_k c_k / c_a) ** (1/4)``.

    Args:
        counts: (19,) from :func:`count_region_points` (background first).

    Returns:
        (18,) float32 weights in vocab order; an affordance with no points gets
        the largest weight of the others (it never occurs in training, so the
        value only matters for consistency).
    """
    counts = np.asarray(counts, dtype=np.float64)
    if counts.shape != (vocab.NUM_AFFORDANCES + 1,):
        raise ValueError(f"counts must have shape (19,), got {counts.shape}")
    top = counts.max()
    if top <= 0:
        raise ValueError("counts are all zero: no ground-truth points to weight")
    aff = counts[1:]
    w = np.where(aff > 0, (top / np.maximum(aff, 1)) ** 0.25, np.nan)
    fill = np.nanmax(w) if np.isfinite(w).any() else 1.0
    return np.nan_to_num(w, nan=fill).astype(np.float32)


def subsample_items(
    items: Sequence[IrasItem | RopsItem],
    n: int,
    rng: np.random.Generator,
    density: float = 0.0,
) -> list:
    """Each item restricted to ``n`` of its points, drawn without replacement.

    Training runs at a lower resolution than the datasets' clouds for speed;
    every per-point array of an item (points, mask, soft, labels) is cut the
    same way.  Items with at most ``n`` points are returned unchanged.

    Args:
        density: 0 draws uniformly; above 0 the draw follows a density
            gradient of that strength (:func:`affsim.model.augment.density_weights`),
            an augmentation.
    """
    out = []
    for it in items:
        idx = subsample_index(it.points, n, rng, density)
        out.append(it if idx is None else take_points(it, idx))
    return out


def subsample_index(
    points: np.ndarray, n: int, rng: np.random.Generator, density: float = 0.0
) -> np.ndarray | None:
    """Sorted indices of ``n`` of the (N, 3) ``points`` (see :func:`subsample_items`),
    or None when there are at most ``n`` (or ``n <= 0``: keep all)."""
    from affsim.model.augment import density_weights

    if n <= 0 or len(points) <= n:
        return None
    p = density_weights(points, density, rng) if density > 0 else None
    return np.sort(rng.choice(len(points), size=n, replace=False, p=p))


def take_points(item: IrasItem | RopsItem, idx: np.ndarray) -> IrasItem | RopsItem:
    """The item restricted to the points ``idx``: every per-point array is cut alike."""
    fields = {"points": item.points[idx], "mask": item.mask[idx]}
    if isinstance(item, IrasItem):
        fields.update(soft=item.soft[idx])
    if item.labels is not None:
        fields.update(labels=item.labels[idx])
    return replace(item, **fields)


def evenly_spaced(n: int, k: int) -> list[int]:
    """Up to ``k`` distinct indices spread evenly over ``range(n)`` (ends included).

    Datasets are ordered by category, so an evenly spaced subset represents
    every category, unlike the first ``k`` items.
    """
    if n <= 0:
        return []
    return np.unique(np.linspace(0, n - 1, num=min(n, k)).round().astype(int)).tolist()
