"""Segmentation metrics on hand-computed cases (model/metrics.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from affsim import vocab
from affsim.model import metrics as M

# Two samples of 4 points.
#   A: gt 1100, scores .9 .2 .7 .1 -> pred 1010: TP 1, FP 1, FN 1 -> IoU 1/3
#   B: gt 1111, scores .8 .6 .9 .7 -> pred 1111: TP 4, FP 0, FN 0 -> IoU 1
SCORES = np.array([[0.9, 0.2, 0.7, 0.1], [0.8, 0.6, 0.9, 0.7]], dtype=np.float32)
GT = np.array([[1, 1, 0, 0], [1, 1, 1, 1]], dtype=bool)


def _result(scores, gt, affs, cats=None, soft=None, **kw) -> M.SegmentationResult:
    m = M.SegmentationMetrics(**kw)
    m.update(
        scores,
        gt,
        gt.astype(np.float32) if soft is None else soft,
        affs,
        cats or ["Mug"] * len(affs),
    )
    return m.compute()


def test_confusion_counts_and_per_sample_ratios() -> None:
    c = M.confusion_counts(M.binarize(SCORES), GT)
    assert c.tp.tolist() == [1, 4] and c.fp.tolist() == [1, 0] and c.fn.tolist() == [1, 0]
    assert c.tn.tolist() == [1, 0] and c.n.tolist() == [4, 4]
    np.testing.assert_allclose(M.iou(c), [1 / 3, 1.0])
    np.testing.assert_allclose(M.accuracy(c), [2 / 4, 1.0])  # (TP + TN) / N
    np.testing.assert_allclose(M.precision(c), [0.5, 1.0])
    np.testing.assert_allclose(M.recall(c), [0.5, 1.0])


def test_instance_level_means_per_sample() -> None:
    inst = _result(SCORES, GT, ["grasp", "grasp"]).instance_level
    assert inst.miou == pytest.approx((1 / 3 + 1) / 2)
    assert inst.macc == pytest.approx((2 / 4 + 1) / 2)  # point accuracy
    assert inst.mprec == pytest.approx(0.75)
    assert inst.mrec == pytest.approx(0.75)
    assert inst.map50 == pytest.approx(0.5)  # 1/3 is not > 0.5, 1 is


def test_macc_is_point_accuracy_not_recall() -> None:
    # 10 points, region 0..2 (3 points)
    gt = np.zeros((1, 10), bool)
    gt[0, :3] = True
    whole = _result(np.ones((1, 10)), gt, ["grasp"]).instance_level
    # whole object: TP 3, FP 7, TN 0 -> accuracy = the region's share 3/10; recall 1
    assert whole.macc == pytest.approx(0.3) and whole.mrec == 1.0
    assert whole.miou == pytest.approx(0.3) and whole.mprec == pytest.approx(0.3)
    # 2 of the region and 1 outside: TP 2, FP 1, FN 1, TN 6 -> accuracy 8/10, recall 2/3
    scores = np.array([[1, 1, 0, 1, 0, 0, 0, 0, 0, 0]], dtype=np.float32)
    part = _result(scores, gt, ["grasp"]).instance_level
    assert part.macc == pytest.approx(0.8) and part.mrec == pytest.approx(2 / 3)
    assert part.miou == pytest.approx(0.5) and part.map50 == 0.0  # IoU 0.5 is not > 0.5


def test_class_level_pools_points_of_a_class() -> None:
    cl = _result(SCORES, GT, ["grasp", "grasp"]).class_level
    # pooled: TP 5, FP 1, FN 1 -> 5/7, not the mean of per-sample IoUs (2/3)
    assert cl.miou == pytest.approx(5 / 7)
    assert cl.macc == pytest.approx(5 / 6)  # TP_c / GT_c
    assert cl.acc == pytest.approx((1 + 1 + 4 + 0) / 8)  # point accuracy: (TP + TN) / N
    g = vocab.AFFORDANCE_INDEX["grasp"]
    assert cl.n_per_class[g] == 2 and cl.iou_per_class[g] == pytest.approx(5 / 7)


def test_class_level_averages_over_present_classes_only() -> None:
    res = _result(SCORES, GT, ["grasp", "cut"], ["Knife", "Knife"])
    cl = res.class_level
    assert cl.miou == pytest.approx((1 / 3 + 1) / 2)  # 16 absent classes do not count as 0
    assert cl.acc == pytest.approx((2 + 4) / (4 + 4))  # points pooled over classes
    assert cl.macc == pytest.approx((0.5 + 1) / 2)
    assert np.isnan(cl.iou_per_class[vocab.AFFORDANCE_INDEX["lay"]])
    assert res.per_affordance["lay"].n == 0 and math.isnan(res.per_affordance["lay"].iou)
    assert list(res.per_affordance) == list(vocab.AFFORDANCES)
    d = res.as_dict()
    assert d["per_affordance"]["lay"]["iou"] is None
    assert d["per_affordance"]["cut"]["iou"] == pytest.approx(1.0)
    json.dumps(d, allow_nan=False)  # NaN became None


def test_empty_prediction_scores_zero_everywhere() -> None:
    scores = np.zeros((1, 4), dtype=np.float32)
    gt = np.array([[1, 1, 0, 0]], dtype=bool)
    c = M.confusion_counts(M.binarize(scores), gt)
    assert M.iou(c)[0] == 0.0 and M.precision(c)[0] == 0.0 and M.recall(c)[0] == 0.0
    # the authors' evaluator skips an empty prediction but counts it: accuracy 0, not TN/N = 1/2
    assert M.accuracy(c)[0] == 0.0
    inst = _result(scores, gt, ["grasp"]).instance_level
    assert (inst.miou, inst.macc, inst.mprec, inst.mrec, inst.map50) == (0.0,) * 5


def test_empty_prediction_on_empty_region_is_zero_not_one() -> None:
    c = M.confusion_counts(np.zeros((1, 3), bool), np.zeros((1, 3), bool))
    assert M.iou(c)[0] == 0.0 and M.accuracy(c)[0] == 0.0
    assert M.precision(c)[0] == 0.0 and M.recall(c)[0] == 0.0
    # one such sample beside a perfect one halves every instance mean: it is counted, as 0
    scores = np.array([[1, 1, 0, 0], [0, 0, 0, 0]], dtype=np.float32)
    gt = np.array([[1, 1, 0, 0], [0, 0, 0, 0]], dtype=bool)
    inst = _result(scores, gt, ["grasp", "grasp"]).instance_level
    assert (inst.miou, inst.macc, inst.mprec, inst.mrec, inst.map50) == (0.5,) * 5


def test_prediction_on_empty_region() -> None:
    # nothing asked, 1 of 4 points predicted: IoU 0, accuracy TN / N = 3/4, P 0, R 0
    c = M.confusion_counts(np.array([[1, 0, 0, 0]], bool), np.zeros((1, 4), bool))
    assert M.iou(c)[0] == 0.0 and M.accuracy(c)[0] == pytest.approx(0.75)
    assert M.precision(c)[0] == 0.0 and M.recall(c)[0] == 0.0


def test_soft_metrics_of_an_empty_region_are_nan() -> None:
    assert math.isnan(M.average_precision(np.ones(3), np.zeros(3, bool)))
    assert math.isnan(M.roc_auc(np.ones(3), np.zeros(3, bool)))
    assert math.isnan(M.average_iou(np.ones(3), np.zeros(3, bool)))


def test_threshold_is_inclusive_and_settable() -> None:
    scores = np.array([[0.5, 0.49, 0.1]], dtype=np.float32)
    gt = np.array([[1, 0, 0]], dtype=bool)
    assert _result(scores, gt, ["grasp"]).instance_level.miou == 1.0  # 0.5 >= 0.5
    assert _result(scores, gt, ["grasp"], threshold=0.4).instance_level.miou == 0.5
    low = _result(scores, gt, ["grasp"], threshold=0.05).instance_level
    assert low.miou == pytest.approx(1 / 3) and low.mprec == pytest.approx(1 / 3)
    assert _result(scores, gt, ["grasp"], threshold=0.6).instance_level.mprec == 0.0
    with pytest.raises(ValueError, match=r"threshold must be in \[0, 1\], got 1.5"):
        M.SegmentationMetrics(threshold=1.5)


def test_average_precision_hand_computed() -> None:
    # ranked: .9 (+), .7 (-), .2 (+), .1 (-): P@R=.5 is 1, P@R=1 is 2/3
    assert M.average_precision(SCORES[0], GT[0]) == pytest.approx(0.5 * 1 + 0.5 * 2 / 3)
    assert M.average_precision(np.array([0.9, 0.8, 0.1]), np.array([1, 1, 0], bool)) == 1.0
    assert M.average_precision(np.full(4, 0.5), GT[0]) == pytest.approx(0.5)  # ties: prevalence


def test_average_precision_matches_the_ranked_definition() -> None:
    rng = np.random.default_rng(0)
    s = rng.random(200)  # no ties: AP = mean over positives of precision at their rank
    g = rng.random(200) < 0.3
    order = np.argsort(-s)
    hits = np.cumsum(g[order])
    expected = np.mean((hits / np.arange(1, 201))[g[order]])
    assert M.average_precision(s, g) == pytest.approx(expected)


def test_roc_auc_perfect_reversed_ties() -> None:
    g = np.array([1, 1, 0, 0], bool)
    assert M.roc_auc(np.array([0.9, 0.8, 0.2, 0.1]), g) == 1.0
    assert M.roc_auc(np.array([0.1, 0.2, 0.8, 0.9]), g) == 0.0
    assert M.roc_auc(np.full(4, 0.3), g) == 0.5
    assert M.roc_auc(SCORES[0], GT[0]) == pytest.approx(3 / 4)  # 3 of 4 pairs ordered
    # a tied pair counts one half: pos .5 vs negs .5 and .1
    assert M.roc_auc(np.array([0.5, 0.5, 0.1]), np.array([1, 0, 0], bool)) == pytest.approx(0.75)


def test_roc_auc_matches_pairwise_count_with_ties() -> None:
    rng = np.random.default_rng(1)
    s = rng.integers(0, 5, 60) / 4.0  # many ties
    g = rng.random(60) < 0.4
    pos, neg = s[g][:, None], s[~g][None, :]
    expected = (np.sum(pos > neg) + 0.5 * np.sum(pos == neg)) / (pos.size * neg.size)
    assert M.roc_auc(s, g) == pytest.approx(expected)


def test_average_ranks() -> None:
    np.testing.assert_allclose(M.average_ranks(np.array([3.0, 1.0, 3.0, 2.0])), [3.5, 1, 3.5, 2])


def test_average_iou() -> None:
    t = np.array([0.0, 0.5, 1.0])
    # t=0: all 4 predicted, IoU 2/4; t=.5: {.9, .7} -> 1/3; t=1: none -> 0
    assert M.average_iou(SCORES[0], GT[0], t) == pytest.approx((0.5 + 1 / 3 + 0) / 3)
    # the released code's 20 thresholds (0, 1/19, ..., 1): a perfect hard prediction
    # loses only threshold 0 (everything selected); a score of exactly 1 passes t = 1
    assert M.average_iou(GT[0].astype(float), GT[0]) == pytest.approx((0.5 + 19) / 20)
    np.testing.assert_array_equal(M.AIOU_THRESHOLDS, np.linspace(0, 1, 20))
    paper = M.AFFORDANCENET_PAPER_THRESHOLDS
    assert paper.size == 100 and paper[-1] == pytest.approx(0.99)
    assert M.average_iou(GT[0].astype(float), GT[0], paper) == pytest.approx((0.5 + 99) / 100)


def test_similarity_and_errors() -> None:
    q = np.array([0.2, 0.8, 0.0, 1.0])
    assert M.similarity(q, q) == pytest.approx(1.0)
    assert M.similarity(q / 2, q) == pytest.approx(1.0)  # scale-free
    assert M.similarity(np.array([1.0, 0.0]), np.array([0.0, 1.0])) == 0.0
    assert M.similarity(np.array([1.0, 1, 0, 0]), np.array([1.0, 0, 0, 0])) == pytest.approx(0.5)
    assert M.similarity(np.zeros(3), np.zeros(3)) == 0.0
    assert M.mean_absolute_error(np.array([1.0, 0.0]), np.array([0.5, 0.5])) == 0.5
    assert M.mean_squared_error(np.array([1.0, 0.0]), np.array([0.5, 0.5])) == 0.25


def test_soft_aggregation_follows_the_papers() -> None:
    scores = np.array([[0.9, 0.8, 0.1, 0.2], SCORES[0], [0.1, 0.2, 0.8, 0.9]], dtype=np.float32)
    gt = np.array([[1, 1, 0, 0]] * 3, dtype=bool)
    soft = np.array([[1.0, 1.0, 0.0, 0.0]] * 3, dtype=np.float32)
    res = _result(scores, gt, ["grasp", "grasp", "cut"], soft=soft)
    # AffordanceNet: per sample, mean per affordance, then mean over affordances
    assert res.per_affordance["grasp"].auc == pytest.approx((1 + 0.75) / 2)
    assert res.per_affordance["cut"].auc == 0.0
    assert res.soft.auc == pytest.approx(((1 + 0.75) / 2 + 0) / 2)
    # reversed ranking: P = 1/3 at R = 1/2, P = 1/2 at R = 1 -> AP 5/12
    assert res.soft.ap == pytest.approx(((1 + 5 / 6) / 2 + 5 / 12) / 2)
    sims = [M.similarity(scores[i], soft[i]) for i in range(3)]
    assert res.soft.sim == pytest.approx(np.mean(sims))  # LASO: mean over samples
    assert res.soft.mae == pytest.approx(np.mean(np.abs(scores - soft)))
    assert res.soft.mse == pytest.approx(np.mean((scores - soft) ** 2))


def test_errors_across_batches_of_different_n() -> None:
    m = M.SegmentationMetrics()
    m.update(
        np.array([[1.0, 0.0]]), np.array([[1, 0]], bool), np.array([[0.0, 1.0]]), ["cut"], ["Knife"]
    )
    m.update(np.ones((1, 4)), np.ones((1, 4), bool), np.ones((1, 4)), ["cut"], ["Knife"])
    res = m.compute()
    assert res.per_sample["mae"].tolist() == [1.0, 0.0]
    # LASO: per-sample MAE, then the mean over samples (not pooled points, 2/6)
    assert res.soft.mae == pytest.approx((1 + 0) / 2)
    assert res.per_affordance["cut"].mae == pytest.approx(0.5)
    # 3D AffordanceNet: squared error pooled over all points
    assert res.soft.mse == pytest.approx(2 / 6) and res.per_affordance["cut"].mse == 2 / 6


def test_batches_accumulate_like_one_batch() -> None:
    rng = np.random.default_rng(2)
    scores = rng.random((6, 50)).astype(np.float32)
    gt = rng.random((6, 50)) < 0.3
    soft = np.clip(gt + rng.random((6, 50)) * 0.2, 0, 1).astype(np.float32)
    affs = ["grasp", "cut", "stab", "grasp", "contain", "pour"]
    cats = ["Knife", "Knife", "Knife", "Mug", "Mug", "Mug"]
    whole = _result(scores, gt, affs, cats, soft)
    m = M.SegmentationMetrics()
    for lo, hi in ((0, 1), (1, 4), (4, 6)):
        m.update(scores[lo:hi], gt[lo:hi], soft[lo:hi], affs[lo:hi], cats[lo:hi])
    parts = m.compute()
    assert parts.as_dict(samples=True) == whole.as_dict(samples=True)
    assert list(whole.per_category) == ["Knife", "Mug"]  # vocab order, seen ones only
    assert whole.per_category["Mug"].n == 3


def test_bad_input_is_a_clear_error() -> None:
    m = M.SegmentationMetrics()
    with pytest.raises(ValueError, match=r"in \[0, 1\]"):
        m.update(SCORES * 2, GT, GT.astype(float), ["grasp"] * 2, ["Mug"] * 2)
    with pytest.raises(ValueError, match="shape"):
        m.update(SCORES, GT[:, :3], GT.astype(float), ["grasp"] * 2, ["Mug"] * 2)
    with pytest.raises(ValueError, match="valid affordance names"):
        m.update(SCORES, GT, GT.astype(float), ["fly", "grasp"], ["Mug"] * 2)
    with pytest.raises(ValueError, match="2 samples"):
        m.update(SCORES, GT, GT.astype(float), ["grasp"], ["Mug"] * 2)
    assert len(m) == 0


def test_empty_accumulator_is_nan_not_an_error() -> None:
    res = M.SegmentationMetrics().compute()
    assert res.n_samples == 0 and math.isnan(res.class_level.miou)
    assert res.as_dict()["instance_level"]["miou"] is None


def test_class_without_tp_fp_fn_scores_zero_and_counts() -> None:
    # grasp: SCORES/GT (pooled TP 5, FP 1, FN 1); cut: one sample, nothing asked, nothing predicted
    scores = np.vstack([SCORES, np.zeros((1, 4), np.float32)])
    gt = np.vstack([GT, np.zeros((1, 4), bool)])
    res = _result(scores, gt, ["grasp", "grasp", "cut"], ["Mug", "Mug", "Knife"])
    cl = res.class_level
    cut = vocab.AFFORDANCE_INDEX["cut"]
    assert cl.iou_per_class[cut] == 0.0 and cl.acc_per_class[cut] == 0.0  # was 1 and NaN
    assert cl.miou == pytest.approx((5 / 7 + 0) / 2)  # the empty class is in the mean, as 0
    assert cl.macc == pytest.approx((5 / 6 + 0) / 2)
    assert cl.acc == pytest.approx((2 + 4 + 4) / 12)  # its 4 true negatives are correct points
    assert res.per_affordance["cut"].iou == 0.0 and res.per_affordance["cut"].acc == 0.0
    assert np.isnan(cl.iou_per_class[vocab.AFFORDANCE_INDEX["lay"]])  # no sample: not averaged
    inst = res.instance_level
    assert inst.miou == pytest.approx((1 / 3 + 1 + 0) / 3)
    assert inst.macc == pytest.approx((1 / 2 + 1 + 0) / 3)
    assert inst.mrec == pytest.approx((1 / 2 + 1 + 0) / 3)
    np.testing.assert_allclose(res.per_sample["accuracy"], [0.5, 1.0, 0.0])
    assert res.per_sample["tn"].tolist() == [1, 0, 4]


def test_counts_without_tn_are_a_clear_error() -> None:
    c = M.Counts(np.array([1]), np.array([0]), np.array([0]))
    assert M.iou(c)[0] == 1.0 and M.recall(c)[0] == 1.0  # these need no point count
    with pytest.raises(ValueError, match="no tn"):
        M.instance_level(c)
    with pytest.raises(ValueError, match="no tn"):
        M.class_level(c, np.array([0]))


def _adllm_instance_reference(pred: np.ndarray, gt: np.ndarray) -> tuple[float, ...]:
    """The rules of 3D-ADLLM's evaluators/affordance_eval.py, one plain loop per sample."""
    sums = np.zeros(5)
    for p, g in zip(pred, gt, strict=True):
        if p.sum() == 0:
            continue  # skipped, but still in the divisor
        inter, union = np.sum(p & g), np.sum(p | g)
        sums += [
            inter / union,
            np.mean(p == g),
            inter / p.sum(),
            inter / g.sum() if g.sum() > 0 else 0.0,
            inter / union > 0.5,
        ]
    return tuple(sums / len(pred))


def test_instance_level_matches_the_authors_rules_with_empty_cases() -> None:
    rng = np.random.default_rng(3)
    gt = rng.random((40, 30)) < rng.random((40, 1))
    pred = rng.random((40, 30)) < rng.random((40, 1))
    gt[:6] = False  # empty regions
    pred[3:9] = False  # empty predictions, 3 of them on empty regions
    pred[9] = True  # whole object
    inst = M.instance_level(M.confusion_counts(pred, gt))
    got = (inst.miou, inst.macc, inst.mprec, inst.mrec, inst.map50)
    np.testing.assert_allclose(got, _adllm_instance_reference(pred, gt), rtol=1e-12)


def test_class_level_matches_openad_pooling() -> None:
    rng = np.random.default_rng(4)
    gt = rng.random((30, 25)) < 0.3
    pred = rng.random((30, 25)) < 0.4
    classes = rng.integers(0, 5, 30)
    assert set(classes.tolist()) == set(range(5))  # so OpenAD's mean over its list is ours
    gt[classes == 4] = False  # class 4: no TP, FP or FN
    pred[classes == 4] = False
    cl = M.class_level(M.confusion_counts(pred, gt), classes)
    # OpenAD utils/eval.py: counts summed per class, divided by (union + 1e-6) / (GT + 1e-6)
    inter = np.array([np.sum(pred[classes == c] & gt[classes == c]) for c in range(5)])
    union = np.array([np.sum(pred[classes == c] | gt[classes == c]) for c in range(5)])
    seen = np.array([np.sum(gt[classes == c]) for c in range(5)])
    assert cl.miou == pytest.approx(np.mean(inter / (union + 1e-6)), abs=1e-6)
    assert cl.macc == pytest.approx(np.mean(inter / (seen + 1e-6)), abs=1e-6)
    assert cl.acc == pytest.approx(np.sum(pred == gt) / pred.size)
    assert cl.iou_per_class[4] == 0.0 and cl.n_per_class[4] == np.sum(classes == 4)
