"""Every folder of tests/ is a package, so pytest imports a test file by its
dotted name (tests.model.test_train) and helpers as tests.<pkg>.helpers: a
folder without ``__init__.py`` would fall back to importing by basename, where
two files of one name break collection."""

from pathlib import Path

TESTS = Path(__file__).parent


def test_every_test_folder_is_a_package() -> None:
    folders = {p.parent for p in TESTS.rglob("*.py")}
    missing = sorted(str(f.relative_to(TESTS.parent)) for f in folders if not (f / "__init__.py").exists())
    assert not missing, f"add an empty __init__.py to: {missing}"
