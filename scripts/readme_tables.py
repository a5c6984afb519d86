"""Regenerate the docs' family, part-to-affordance and question-count tables from the code.

Run: ``python scripts/readme_tables.py`` (the tables are kept in code, in each
family module and the instruction bank; this copies them into docs/objects.md
and docs/datasets.md between the markers).
"""

from __future__ import annotations

import re
from pathlib import Path

from affsim import catalog
from affsim.io import write_text

DOCS = Path(__file__).resolve().parents[1] / "docs"
# page -> (marker, the function that writes the table)
TABLES = {
    "objects.md": {"families": catalog.format_variants, "part-table": catalog.format_markdown},
    "datasets.md": {"instruction-counts": catalog.format_instruction_counts},
}


def _replace(text: str, name: str, body: str) -> str:
    pattern = re.compile(rf"(<!-- begin {name} -->\n).*?(<!-- end {name} -->)", re.S)
    return pattern.sub(lambda m: m.group(1) + body.strip() + "\n" + m.group(2), text)


def main() -> None:
    for page, tables in TABLES.items():
        path = DOCS / page
        text = path.read_text(encoding="utf-8")
        for marker, table in tables.items():
            text = _replace(text, marker, table())
        write_text(path, text)
        print(f"updated {path}")


if __name__ == "__main__":
    main()
