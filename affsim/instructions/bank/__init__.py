"""Hand-written reasoning questions, one module per category.

Each module defines ``QUESTIONS: dict[str, tuple[Question, ...]]`` mapping a
canonical affordance of the category to its questions.
"""
