"""No tracked file is over 500 lines (issue 20's bar), except the generated
tables: benchmarks/RESULTS.md, which the benchmarks write section by section.
A file that grows past the limit is usually two modules."""

from __future__ import annotations

import subprocess

import pytest

from tests.helpers import ROOT

MAX_LINES = 500
GENERATED = {"benchmarks/RESULTS.md"}
# the instruction bank is data (questions per affordance), generated tables too
GENERATED_FOLDERS = ("affsim/instructions/bank/",)
BINARY = (".safetensors", ".png", ".npz", ".gguf", ".mp4", ".pkl", ".pt")


def _tracked() -> list[str]:
    try:
        out = subprocess.run(
            ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: the tracked files are unknown")
    return out.splitlines()


@pytest.mark.subprocess
def test_no_file_is_over_500_lines() -> None:
    long = []
    for name in _tracked():
        if name in GENERATED or name.startswith(GENERATED_FOLDERS) or name.endswith(BINARY):
            continue
        path = ROOT / name
        if not path.is_file():
            continue
        n = path.read_bytes().count(b"\n")
        if n > MAX_LINES:
            long.append(f"{name} ({n} lines)")
    assert not long, f"split these into modules of one job each: {long}"
