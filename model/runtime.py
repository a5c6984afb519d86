"""How each model kind turns a batch into losses (training) and scores (inference).

One place that knows the differences between the kinds, so that the trainer,
the validation loop and :class:`affsim.model.predictor.AffordancePredictor` share it:

=========== ================================ =====================================
kind        input                            loss
=========== ================================ =====================================
rops        points + text features           mask loss on the referred part
                                             + dense label head (BCE + Dice, 18 labels)
adllm       points + question (the LLM)      answer cross-entropy + weighted mask
                                             + affordance classifier on <AFF> (CE)
                                             + dense label head (BCE + Dice)
openad      points + text features           weighted mask loss
closed_set  points + text features           weighted mask + 18 label maps (BCE)
                                             + question classifier (CE)
=========== ================================ =====================================
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from affsim.model.data import Batch
from affsim.model.losses import MaskLoss, dense_label_loss, dense_label_parts, mask_loss

TEXT_KINDS = ("rops", "openad", "closed_set")  # kinds prompted by sentence embeddings


@dataclass(frozen=True)
class LossWeights:
    """Weights of the loss terms and the mask loss variant (the ablation switches)."""

    mask: float = 1.0  # weight of the mask loss
    text: float = 1.0  # weight of the answer cross-entropy (adllm)
    affordance: float = 0.0  # weight of the <AFF> affordance classifier (adllm; 0: off)
    dense: float = 0.0  # weight of the segmenter's dense label head (rops, adllm; 0: off)
    mask_kind: MaskLoss = "bce+dice"  # "bce+dice", "bce" (BCE only) or "dice" (Dice only)


@dataclass(frozen=True, eq=False)
class LossTerm:
    """One term of a batch's loss: a mean over ``count`` units.

    The units are what the term averages over: items, clouds, or the labels
    present in the clouds (the dense Dice).  A distributed step weighs each
    rank's term by its share of the global count (:mod:`affsim.model.train_dist`).
    """

    name: str  # the logged term it belongs to ("dense" has two parts when split)
    value: torch.Tensor  # scalar
    count: float | torch.Tensor  # units of the mean (a scalar tensor for present labels)


class ModelRuntime:
    """A model of one kind plus the frozen text encoder it needs (if any).

    Args:
        kind: "rops", "adllm", "openad" or "closed_set".
        model: the module.
        text_encoder: a :class:`affsim.model.text_encoder.TextEncoder` for the text kinds.
    """

    def __init__(self, kind: str, model: nn.Module, text_encoder=None) -> None:
        if kind in TEXT_KINDS and text_encoder is None:
            raise ValueError(f"a {kind} model needs a text encoder")
        self.kind, self.model, self.text_encoder = kind, model, text_encoder

    def _text(self, texts: list[str], like: torch.Tensor) -> torch.Tensor:
        return self.text_encoder.encode(texts).to(like)

    def losses(
        self, batch: Batch, affordance_weights: torch.Tensor | None, w: LossWeights
    ) -> tuple[torch.Tensor, dict[str, float]]:
        """The total loss of a batch and its named terms.

        Args:
            batch: on the model's device.
            affordance_weights: (18,) unbalanced factors, or None (the ablation
                without them; ROPS items never use them).
        """
        terms = {t.name: t.value for t in self.loss_terms(batch, affordance_weights, w)}
        total = sum(terms.values())
        return total, {k: float(v.detach()) for k, v in terms.items()}

    def loss_terms(
        self,
        batch: Batch,
        affordance_weights: torch.Tensor | None,
        w: LossWeights,
        split: bool = False,
    ) -> list[LossTerm]:
        """The weighted terms of :meth:`losses`, each with the count it averages over.

        Args:
            split: give the dense label loss as its two parts (BCE over
                clouds, Dice over present labels), both named "dense"; without
                it the dense term is one (whose count is that of its BCE).
        """
        x = batch.points
        # Several items of one cloud: the point networks see each cloud once.
        first = batch.first_of_clouds() if batch.cloud is not None else None
        clouds = x if first is None else x[first]
        cloud_labels = batch.labels if first is None else batch.labels[first]
        sample_w = None
        if affordance_weights is not None and self.kind != "rops":
            sample_w = affordance_weights.to(x)[batch.affordance]
        terms: dict[str, torch.Tensor] = {}
        n_items, n_clouds = len(batch), clouds.shape[0]
        dense = None
        if self.kind == "adllm":
            out = self.model(clouds, batch.texts, cloud=batch.cloud)
            dense = out.dense_logits
            terms["text"] = w.text * out.text_loss
            if w.affordance > 0 and out.affordance_logits is not None:
                terms["affordance"] = w.affordance * F.cross_entropy(
                    out.affordance_logits.float(), batch.affordance
                )
            logits = out.mask_logits
        elif self.kind == "closed_set":
            labels = self.model.label_logits(clouds)
            labels = labels if batch.cloud is None else labels[batch.cloud]
            question = self.model.question_logits(self._text(batch.texts, x))
            terms["labels"] = F.binary_cross_entropy_with_logits(labels, batch.labels)
            terms["question"] = F.cross_entropy(question, batch.affordance)
            logits = self.model.combine(labels, question)
        elif self.kind == "rops":
            seg = self.model.segment(clouds, self._text(batch.texts, x), batch.cloud)
            logits, dense = seg.mask_logits, seg.dense_logits
        else:
            logits = self.model(clouds, self._text(batch.texts, x), batch.cloud)
        terms["mask"] = w.mask * mask_loss(logits, batch.mask, sample_w, w.mask_kind)
        # Every term so far is a mean over items (the answer is one token
        # sequence for every question, so its cross-entropy too).
        out = [LossTerm(k, v, n_items) for k, v in terms.items()]
        if w.dense > 0 and dense is not None:
            if split:
                bce, dice, present = dense_label_parts(dense.float(), cloud_labels)
                out.append(LossTerm("dense", w.dense * bce, n_clouds))
                out.append(LossTerm("dense", w.dense * dice / present.clamp(min=1), present))
            else:
                loss = w.dense * dense_label_loss(dense.float(), cloud_labels)
                out.append(LossTerm("dense", loss, n_clouds))
        return out

    def dense_loss(self, points: torch.Tensor, labels: torch.Tensor) -> torch.Tensor:
        """The dense label loss of clouds that no question is asked of.

        Args:
            points: (C, N, 3) normalised clouds.
            labels: (C, N, 18) in [0, 1].
        """
        return dense_label_loss(self._dense_logits(points).float(), labels)

    def dense_loss_terms(self, points: torch.Tensor, labels: torch.Tensor) -> list[LossTerm]:
        """:meth:`dense_loss` as its two parts (see :meth:`loss_terms`'s ``split``),
        unweighted and named "dense_extra"."""
        bce, dice, present = dense_label_parts(self._dense_logits(points).float(), labels)
        return [
            LossTerm("dense_extra", bce, points.shape[0]),
            LossTerm("dense_extra", dice / present.clamp(min=1), present),
        ]

    def _dense_logits(self, points: torch.Tensor) -> torch.Tensor:
        segmenter = getattr(self.model, "segmenter", None)
        if self.kind not in ("rops", "adllm") or segmenter is None:
            raise ValueError(f"a {self.kind} model has no dense label head")
        return segmenter.dense_logits(points)

    @torch.no_grad()
    def scores_and_dense(
        self, xyz: torch.Tensor, texts: list[str]
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """:meth:`scores` (B, N) and, from the same forward pass, the dense head's
        label probabilities (B, N, 18) (None for a model without the head)."""
        if self.kind == "adllm":
            out = self.model(xyz, texts, text_loss=False)
            dense = out.dense_logits
        elif self.kind == "rops":
            out = self.model.segment(xyz, self._text(texts, xyz))
            dense = out.dense_logits
        else:
            return self.scores(xyz, texts), None
        return out.mask_logits.sigmoid(), None if dense is None else dense.sigmoid()

    @torch.no_grad()
    def scores(self, xyz: torch.Tensor, texts: list[str]) -> torch.Tensor:
        """Per-point probabilities (B, N) for normalised points (B, N, 3).

        3D-ADLLM here uses the teacher-forced answer (one batched pass); use
        :meth:`affsim.model.adllm.AffordanceLLM.answer` to generate the text first.
        """
        if self.kind == "adllm":
            return self.model(xyz, texts, text_loss=False).mask_logits.sigmoid()
        return self.model(xyz, self._text(texts, xyz)).sigmoid()
