"""Instructions: reasoning questions, templates, answers and part expressions.

Sources of text for one (category, affordance) pair:

* **reasoning** questions, hand-written (``affsim/instructions/bank``), ten per
  pair, each with a held-out paraphrase;
* **templates**, plain requests that name the affordance ("Please locate the
  areas of the mug with function of grasp."), instantiated with the canonical
  name or with a synonym.

Splits (``InstructionSplit``):

* ``train``: reasoning texts and templates with the canonical name or a
  training synonym.  Nothing that contains a held-out synonym.
* ``closed``: closed-set evaluation; the same pool as ``train`` (the shapes are
  held out, the wording is not), as in the 3D-AffordanceLLM IRAS setting.
* ``paraphrase``: the held-out paraphrases; none of them is in ``train``.
* ``open``: open-set evaluation; text that never names the affordance:
  templates with the held-out synonyms, and held-out paraphrases that contain
  no canonical affordance word.

The answer is always ``"Sure, it is <AFF>."``; ROPS uses referring
expressions for parts ("the handle of the mug").
"""

from __future__ import annotations

import importlib
import re
from functools import cache
from typing import Literal

import numpy as np

from affsim import vocab
from affsim.instructions.types import Question

__all__ = [
    "AFF_TOKEN",
    "ANSWER",
    "HELD_OUT_SYNONYMS",
    "INSTRUCTION_SPLITS",
    "STYLES",
    "TRAIN_SYNONYMS",
    "InstructionSplit",
    "Question",
    "Style",
    "choose",
    "instructions",
    "part_expressions",
    "part_kind",
    "question_bank",
]

AFF_TOKEN = "<AFF>"
ANSWER = f"Sure, it is {AFF_TOKEN}."

InstructionSplit = Literal["train", "closed", "paraphrase", "open"]
INSTRUCTION_SPLITS: tuple[str, ...] = ("train", "closed", "paraphrase", "open")
Style = Literal["reasoning", "template", "both"]
STYLES: tuple[str, ...] = ("reasoning", "template", "both")

# The last two synonyms of each affordance never appear in training text.
HELD_OUT_SYNONYMS = {a: words[-2:] for a, words in vocab.SYNONYMS.items()}
TRAIN_SYNONYMS = {a: words[:-2] for a, words in vocab.SYNONYMS.items()}

# Templates naming the affordance ({affordance}: canonical display name).
CANONICAL_TEMPLATES: tuple[str, ...] = (
    "Please locate the areas of the {category} with function of {affordance}.",
    "Which part of this {category} can be used to {affordance}?",
    "Segment the {affordance} region of the {category}.",
    "Where is the {affordance} affordance on this {category}?",
    "Show me the part of the {category} that affords {affordance}.",
)
# Templates with a synonym in place of the affordance name.
SYNONYM_TEMPLATES: tuple[str, ...] = (
    "Which part of this {category} would you use to {verb}?",
    "Where on the {category} should I {verb}?",
    "Point to the region of the {category} meant to {verb}.",
)
PART_EXPRESSION_TEMPLATES: tuple[str, ...] = (
    "the {part} of the {category}",
    "the {category}'s {part}",
    "the {part} part of this {category}",
    "segment the {part} of the {category}",
)

_BANK_MODULE = "affsim.instructions.bank.{}"


def _module_name(category: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", category).lower()


def category_word(category: str) -> str:
    """Natural wording of a category in a sentence (StorageFurniture -> cabinet)."""
    if not vocab.is_known_category(category):
        # A new category ("Kettle", "CoffeeMaker", "paper_towel"): its name in plain words.
        spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", " ", vocab.object_category(category))
        return " ".join(spaced.replace("_", " ").replace("-", " ").split()).lower()
    cat = vocab.canonical_category(category)
    special = {
        "StorageFurniture": "cabinet",
        "TrashCan": "trash can",
        "Earphone": "headphones",
        "Display": "monitor",
    }
    return special.get(cat, cat.lower())


@cache
def question_bank(category: str) -> dict[str, tuple[Question, ...]]:
    """The hand-written reasoning questions of ``category``, by affordance."""
    cat = vocab.canonical_category(category)
    module = importlib.import_module(_BANK_MODULE.format(_module_name(cat)))
    questions = dict(module.QUESTIONS)
    expected = set(vocab.category_affordances(cat))
    if set(questions) != expected:
        raise RuntimeError(
            f"{cat} question bank covers {sorted(questions)}, expected {sorted(expected)}"
        )
    return questions


def _mentions(text: str, phrase: str) -> bool:
    # Any inflection counts ("pour" matches "pouring"); erring toward a match
    # keeps the open-set split clean at the cost of a few unrelated words.
    return re.search(rf"\b{re.escape(phrase.lower())}\w*", text.lower()) is not None


def names_an_affordance(text: str) -> bool:
    """Whether ``text`` contains a canonical affordance word in any inflection."""
    words = {w for a in vocab.AFFORDANCES for w in a.split("_")}
    return any(_mentions(text, w) for w in words)


def contains_held_out_synonym(text: str) -> bool:
    """Whether ``text`` uses any held-out synonym, in any inflection."""
    return any(_mentions(text, s) for words in HELD_OUT_SYNONYMS.values() for s in words)


def _templates(category: str, affordance: str, split: str) -> list[str]:
    cat = category_word(category)
    if split in ("train", "closed"):
        out = [
            t.format(category=cat, affordance=vocab.display_name(affordance))
            for t in CANONICAL_TEMPLATES
        ]
        out += [
            t.format(category=cat, verb=v)
            for t in SYNONYM_TEMPLATES
            for v in TRAIN_SYNONYMS[affordance]
        ]
        return out
    if split == "open":
        return [
            t.format(category=cat, verb=v)
            for t in SYNONYM_TEMPLATES
            for v in HELD_OUT_SYNONYMS[affordance]
        ]
    return []  # templates have no paraphrase split


def _reasoning(category: str, affordance: str, split: str) -> list[str]:
    qs = question_bank(category)[affordance]
    if split in ("train", "closed"):
        return [q.text for q in qs if not contains_held_out_synonym(q.text)]
    if split == "paraphrase":
        return [q.paraphrase for q in qs]
    # open: held-out text that never names an affordance
    return [q.paraphrase for q in qs if not names_an_affordance(q.paraphrase)] + [
        q.text for q in qs if contains_held_out_synonym(q.text) and not names_an_affordance(q.text)
    ]


@cache
def instructions(
    category: str, affordance: str, split: InstructionSplit = "train", style: Style = "both"
) -> tuple[str, ...]:
    """All instructions for a (category, affordance) pair in one split and style.

    A category outside the 23 (an imported "Kettle") has no hand-written
    reasoning questions: its instructions are the templates, with the
    canonical name and the synonyms of the split, and the category named in
    plain words (:func:`category_word`); any of the 18 affordances may be asked.

    Raises:
        ValueError: unknown affordance, split or style, a bad category name,
            an affordance one of the 23 categories does not have, or a split
            and style with no text (a new category's reasoning questions).
    """
    aff = vocab.canonical_affordance(affordance, allow_synonyms=False)
    if not vocab.is_known_category(category):
        return _new_category_instructions(vocab.object_category(category), aff, split, style)
    cat = vocab.canonical_category(category)
    if aff not in vocab.category_affordances(cat):
        raise ValueError(
            f"{cat} has no {aff!r} affordance; it has: {', '.join(vocab.category_affordances(cat))}"
        )
    if split not in INSTRUCTION_SPLITS:
        raise ValueError(
            f"unknown instruction split {split!r}; valid: {', '.join(INSTRUCTION_SPLITS)}"
        )
    if style not in STYLES:
        raise ValueError(f"unknown instruction style {style!r}; valid: {', '.join(STYLES)}")
    out: list[str] = []
    if style in ("reasoning", "both"):
        out += _reasoning(cat, aff, split)
    if style in ("template", "both") and not (style == "both" and split == "paraphrase"):
        out += _templates(cat, aff, split)
    if not out:
        raise ValueError(f"no {style} instructions for {cat}/{aff} in split {split!r}")
    return tuple(dict.fromkeys(out))


def _new_category_instructions(cat: str, aff: str, split: str, style: str) -> tuple[str, ...]:
    """Templates only: a new category has no reasoning bank (see :func:`instructions`)."""
    if split not in INSTRUCTION_SPLITS:
        raise ValueError(
            f"unknown instruction split {split!r}; valid: {', '.join(INSTRUCTION_SPLITS)}"
        )
    if style not in STYLES:
        raise ValueError(f"unknown instruction style {style!r}; valid: {', '.join(STYLES)}")
    out = _templates(cat, aff, split) if style in ("template", "both") else []
    if not out:
        raise ValueError(
            f"no {style} instructions for the new category {cat!r} ({aff}) in split {split!r}: "
            "a category outside the 23 has template questions only (no hand-written reasoning "
            "or paraphrase text); use style 'template' or 'both' with instruction_split "
            "'train', 'closed' or 'open'"
        )
    return tuple(dict.fromkeys(out))


def choose(pool: tuple[str, ...], rng: np.random.Generator | None, index: int = 0) -> str:
    """Pick one instruction: at random with ``rng`` (training), else fixed by ``index``."""
    if rng is None:
        return pool[index % len(pool)]
    return pool[int(rng.integers(len(pool)))]


def part_kind(part: str) -> str:
    """A part's name without its number: ``door_handle_1`` -> ``door_handle`` (``handle`` stays)."""
    return re.sub(r"_\d+$", "", part)


def part_expressions(category: str, part: str) -> tuple[str, ...]:
    """Referring expressions for a part, for ROPS ("the handle of the mug")."""
    cat = category_word(category)
    name = part.replace("_", " ")
    return tuple(t.format(part=name, category=cat) for t in PART_EXPRESSION_TEMPLATES)
