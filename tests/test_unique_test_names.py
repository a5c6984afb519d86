"""pytest imports test files by basename (no __init__.py): two with one name break collection."""

from collections import Counter
from pathlib import Path


def test_test_file_basenames_are_unique() -> None:
    names = Counter(p.name for p in (Path(__file__).parent).rglob("test_*.py"))
    assert not [n for n, k in names.items() if k > 1], "rename one of these test files"
