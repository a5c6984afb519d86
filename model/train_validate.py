"""Validation during training: IoU and question sensitivity on a fixed set of validation items."""

from __future__ import annotations

import numpy as np

from affsim.dataset.reader import IrasItem
from affsim.model import metrics
from affsim.model.data import collate, subsample_items
from affsim.model.runtime import ModelRuntime


def validate(
    runtime: ModelRuntime, dataset, indices: list[int], batch_size: int, device, points: int = 0
) -> dict:
    """Class- and instance-level IoU on the given validation items (threshold 0.5),
    at the training resolution (a fixed random subset of ``points`` per item).

    For IRAS items it also asks each item's cloud about another affordance of
    its shape that the view shows (:func:`affsim.model.sensitivity.swap_affordance`)
    and reports how far the model reads the question: ``val_overlap``, the
    mean IoU between the two predicted masks (1.0 = the question is ignored),
    beside ``val_overlap_gt`` for the true regions, and ``val_swapped_miou_i``,
    the swapped masks scored against the original regions.  A model with a
    dense label head also gets ``val_dense_miou_i`` / ``val_dense_miou_c``: the
    head's map of the asked affordance alone, thresholded at 0.5.
    """
    from affsim import instructions, vocab
    from affsim.model.sensitivity import mask_overlap, swap_affordance

    runtime.model.eval()
    preds, gts, classes, dense_preds = [], [], [], []
    own, swapped, swapped_gt = [], [], []
    rng = np.random.default_rng(0)
    for s in range(0, len(indices), batch_size):
        chunk = indices[s : s + batch_size]
        items = subsample_items([dataset[i] for i in chunk], points, rng)
        batch = collate(items).to(device)
        scores, dense = runtime.scores_and_dense(batch.points, batch.texts)
        pred = (scores >= 0.5).cpu().numpy()
        preds.append(pred)
        gts.append(batch.mask.bool().cpu().numpy())
        classes.append(batch.affordance.cpu().numpy())
        if not isinstance(items[0], IrasItem):
            continue
        if dense is not None:
            # The dense head's own map of the asked affordance: what the
            # backbone knows before any question is read.
            col = batch.affordance.to(dense.device)[:, None, None].expand(-1, dense.shape[1], 1)
            dense_preds.append((dense.gather(2, col)[..., 0] >= 0.5).cpu().numpy())
        pick, texts, other_gt = [], [], []
        for j, (i, it) in enumerate(zip(chunk, items, strict=True)):
            present = [
                a
                for a in vocab.category_affordances(it.category)
                if it.labels[:, vocab.AFFORDANCE_INDEX[a]].any()
            ]
            b = swap_affordance(it.affordance, present, i)
            if b is None:
                continue
            pool = instructions.instructions(it.category, b, "closed", "both")
            pick.append(j)
            texts.append(instructions.choose(pool, None, index=i))
            other_gt.append(it.labels[:, vocab.AFFORDANCE_INDEX[b]])
        if pick:
            sw = runtime.scores(batch.points[pick], texts) >= 0.5
            own.append(pred[pick])
            swapped.append(sw.cpu().numpy())
            swapped_gt.append((np.stack(other_gt), gts[-1][pick]))
    if not preds:
        return {}
    counts = metrics.confusion_counts(np.concatenate(preds), np.concatenate(gts))
    out = {"val_miou_i": metrics.instance_level(counts).miou}
    cls = np.concatenate(classes)
    if (cls >= 0).all():
        out["val_miou_c"] = metrics.class_level(counts, cls).miou
    if dense_preds:
        dense_counts = metrics.confusion_counts(np.concatenate(dense_preds), np.concatenate(gts))
        out["val_dense_miou_i"] = metrics.instance_level(dense_counts).miou
        out["val_dense_miou_c"] = metrics.class_level(dense_counts, cls).miou
    if own:
        a, b = np.concatenate(own), np.concatenate(swapped)
        other = np.concatenate([g for g, _ in swapped_gt])
        mine = np.concatenate([g for _, g in swapped_gt])
        out["val_overlap"] = float(mask_overlap(a, b).mean())
        out["val_overlap_gt"] = float(mask_overlap(mine, other).mean())
        sw_counts = metrics.confusion_counts(b, mine)
        out["val_swapped_miou_i"] = metrics.instance_level(sw_counts).miou
    return out
