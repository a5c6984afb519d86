"""The record type of the hand-written question bank."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Question:
    """One reasoning question and its held-out paraphrase.

    Attributes:
        text: the question used for training and closed-set evaluation.
        paraphrase: the same request in other words; it never appears in
            training and forms the held-out paraphrase split.
    """

    text: str
    paraphrase: str

    def __post_init__(self) -> None:
        for field, value in (("text", self.text), ("paraphrase", self.paraphrase)):
            if not value or not value.strip() or not value.isprintable():
                raise ValueError(f"question {field} must be printable, non-empty text: {value!r}")
        if self.text.strip().lower() == self.paraphrase.strip().lower():
            raise ValueError(f"paraphrase must differ from the question: {self.text!r}")
