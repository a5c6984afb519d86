"""Regenerate the README's family and part-to-affordance tables from the code.

Run: ``python scripts/readme_tables.py`` (the tables are kept in code, in each
family module; this copies them into README.md between the markers).
"""

from __future__ import annotations

import re
from pathlib import Path

from affsim import catalog
from affsim.io import write_text

README = Path(__file__).resolve().parents[1] / "README.md"


def _replace(text: str, name: str, body: str) -> str:
    pattern = re.compile(rf"(<!-- begin {name} -->\n).*?(<!-- end {name} -->)", re.S)
    return pattern.sub(lambda m: m.group(1) + body.strip() + "\n" + m.group(2), text)


def main() -> None:
    text = README.read_text(encoding="utf-8")
    text = _replace(text, "families", catalog.format_variants())
    text = _replace(text, "part-table", catalog.format_markdown())
    text = _replace(text, "instruction-counts", catalog.format_instruction_counts())
    write_text(README, text)
    print(f"updated {README}")


if __name__ == "__main__":
    main()
