"""The instruction bank: coverage, splits and their separation."""

from __future__ import annotations

import numpy as np
import pytest

from affsim import instructions as ins
from affsim import vocab

PAIRS = [(c, a) for c in vocab.CATEGORIES for a in vocab.category_affordances(c)]


@pytest.mark.parametrize("category", vocab.CATEGORIES)
def test_every_pair_has_ten_reasoning_questions(category: str) -> None:
    bank = ins.question_bank(category)
    assert set(bank) == set(vocab.category_affordances(category))
    for aff, qs in bank.items():
        assert len(qs) >= 10, (category, aff)
        texts = [q.text for q in qs] + [q.paraphrase for q in qs]
        assert len(set(texts)) == len(texts), "questions and paraphrases are distinct"
        for t in texts:
            assert t.isascii() and t.isprintable() and len(t.split()) >= 5, t


def test_reasoning_questions_are_unique_across_the_bank() -> None:
    seen: dict[str, tuple[str, str]] = {}
    for c, a in PAIRS:
        for q in ins.question_bank(c)[a]:
            for t in (q.text, q.paraphrase):
                assert t.lower() not in seen, f"{t!r} is in {seen.get(t.lower())} and {(c, a)}"
                seen[t.lower()] = (c, a)
    assert len(seen) >= 2 * 10 * len(PAIRS)


@pytest.mark.parametrize(("category", "affordance"), PAIRS)
def test_splits_are_non_empty_and_separated(category: str, affordance: str) -> None:
    train = set(ins.instructions(category, affordance, "train"))
    para = set(ins.instructions(category, affordance, "paraphrase"))
    open_ = set(ins.instructions(category, affordance, "open"))
    assert len(ins.instructions(category, affordance, "train", "reasoning")) >= 5
    assert len(para) >= 10 and len(open_) >= 6
    assert not train & para, "held-out paraphrases never appear in training"
    assert not train & open_, "open-set text never appears in training"
    for t in train:
        assert not ins.contains_held_out_synonym(t), t
    for t in open_:
        assert not ins.names_an_affordance(t), f"open-set text names an affordance: {t!r}"
    assert ins.instructions(category, affordance, "closed") == ins.instructions(
        category, affordance, "train"
    )


def test_templates_name_the_affordance_and_category() -> None:
    t = ins.instructions("StorageFurniture", "open", "train", "template")
    assert "Please locate the areas of the cabinet with function of open." in t
    w = ins.instructions("Mug", "wrap_grasp", "train", "template")
    assert any("wrap grasp" in x for x in w)
    o = ins.instructions("Knife", "cut", "open", "template")
    assert all(any(s in x for s in ins.HELD_OUT_SYNONYMS["cut"]) for x in o)


def test_answer_and_part_expressions() -> None:
    assert ins.ANSWER == "Sure, it is <AFF>."
    exprs = ins.part_expressions("Mug", "handle")
    assert "the handle of the mug" in exprs and len(set(exprs)) == len(exprs)


def test_choose_is_random_in_training_and_fixed_for_evaluation() -> None:
    pool = ins.instructions("Mug", "grasp", "train")
    assert ins.choose(pool, None, index=3) == ins.choose(pool, None, index=3) == pool[3]
    draws = {ins.choose(pool, np.random.default_rng(s)) for s in range(40)}
    assert len(draws) > 5


def test_bad_requests_raise_clear_errors() -> None:
    with pytest.raises(ValueError, match="Mug has no 'cut' affordance"):
        ins.instructions("Mug", "cut")
    with pytest.raises(ValueError, match="unknown instruction split"):
        ins.instructions("Mug", "grasp", "weird")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown instruction style"):
        ins.instructions("Mug", "grasp", "train", "poetry")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="paraphrase must differ"):
        ins.Question("Where is it?", "where is it?")
