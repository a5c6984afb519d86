"""The README is a front page that works: its commands, its tour, its links, its tables."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from affsim import catalog

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
DOCS = ROOT / "docs"


def test_readme_opens_with_the_two_commands() -> None:
    head = README.split("## ", 1)[0]
    assert "make demo" in head and "make test" in head


def test_readme_links_resolve() -> None:
    links = re.findall(r"\]\(([^)#]+)\)", README)
    assert len(links) >= 10
    missing = [link for link in links if not (ROOT / link).exists()]
    assert not missing, f"README links to files that do not exist: {missing}"


def test_no_doc_points_outside_the_repository() -> None:
    # a clone has no ../shared: the design document lives in docs/
    for page in [ROOT / "README.md", *DOCS.glob("*.md")]:
        text = page.read_text(encoding="utf-8")
        assert "../shared/ARCHITECTURE.md" not in text, page


def test_part_table_is_current() -> None:
    page = (DOCS / "objects.md").read_text(encoding="utf-8")
    assert catalog.format_markdown() in page, "run python scripts/readme_tables.py"


def test_family_list_and_question_counts_are_current() -> None:
    assert catalog.format_variants() in (DOCS / "objects.md").read_text(encoding="utf-8"), (
        "run python scripts/readme_tables.py"
    )
    assert catalog.format_instruction_counts() in (DOCS / "datasets.md").read_text(
        encoding="utf-8"
    ), "run python scripts/readme_tables.py"


@pytest.mark.subprocess
@pytest.mark.slow
def test_the_tour_runs_as_printed(tmp_path: Path) -> None:
    blocks = re.findall(r"```python\n(.*?)```", README, re.S)
    assert blocks, "the README has no Python tour"
    (tmp_path / "tour.py").write_text(blocks[0])
    env = {**os.environ, "MUJOCO_GL": "egl", "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, "tour.py"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "oracle grasp: True" in done.stdout
    assert re.search(r"touch success of 'the highest points': \d+%", done.stdout), done.stdout
