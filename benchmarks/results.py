"""Write one benchmark's section of benchmarks/RESULTS.md, leaving the others.

Each suite owns the text between ``<!-- begin NAME -->`` and ``<!-- end NAME -->``;
rewriting it is atomic, so an interrupted run never truncates the file.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import re
from pathlib import Path

from affsim.io import write_text

RESULTS = Path(__file__).with_name("RESULTS.md")
HEADER = "# affsim benchmark results\n\nEvery table below was written by the command above it.\n"


def machine() -> str:
    """A one-line description of this machine."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return f"{cpu}, {cores} cores, Python {platform.python_version()}"


def update_section(name: str, title: str, command: str, body: str, path: Path = RESULTS) -> Path:
    """Replace (or append) the section ``name`` of RESULTS.md."""
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    section = (
        f"<!-- begin {name} -->\n## {title}\n\n"
        f"Command: `{command}`  \nMachine: {machine()}  \nDate: {stamp}\n\n{body.strip()}\n"
        f"<!-- end {name} -->"
    )
    text = path.read_text(encoding="utf-8") if path.exists() else HEADER
    pattern = re.compile(
        rf"<!-- begin {re.escape(name)} -->.*?<!-- end {re.escape(name)} -->", re.S
    )
    text = (
        pattern.sub(lambda _: section, text)
        if pattern.search(text)
        else text.rstrip() + "\n\n" + section
    )
    return write_text(path, text.rstrip() + "\n")
