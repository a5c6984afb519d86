"""The README's generated tables match the code they document."""

from pathlib import Path

from affsim import catalog

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")


def test_readme_opens_with_the_two_commands() -> None:
    head = README.split("## ", 1)[0]
    assert "make demo" in head and "make test" in head


def test_part_table_is_current() -> None:
    assert catalog.format_markdown() in README, "run python scripts/readme_tables.py"


def test_family_list_and_question_counts_are_current() -> None:
    assert catalog.format_variants() in README, "run python scripts/readme_tables.py"
    assert catalog.format_instruction_counts() in README, "run python scripts/readme_tables.py"
