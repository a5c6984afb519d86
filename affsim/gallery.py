"""``affsim gallery``: the procedural object library, drawn.

Builds one object of every category from the procedural library, writes a
contact sheet and one region picture per category into a report folder, and
prints the part-to-affordance table.  (``make demo``, the benchmark demo in
:mod:`affsim.benchmarks.demo`, includes this gallery in its report.)
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from affsim import catalog, vocab
from affsim.io import write_text
from affsim.objects import make_object


@dataclass(frozen=True)
class GalleryConfig:
    """``affsim gallery``."""

    out: Path = Path("reports/gallery")  # report folder
    seed: int = 0  # object seed for every category


def run(cfg: GalleryConfig) -> Path:
    """Write the gallery report and return the path of its index page."""
    from affsim.viz import draw_gallery, draw_object

    out = Path(cfg.out)
    (out / "objects").mkdir(parents=True, exist_ok=True)
    objects, lines = [], ["# affsim gallery: the procedural object library", ""]
    start = time.perf_counter()
    for cat in tqdm(vocab.CATEGORIES, desc="objects", unit="category"):
        obj = make_object(cat, cfg.seed)
        objects.append(obj)
        aff = vocab.category_affordances(cat)[0]
        png = draw_object(
            obj, out / "objects" / f"{cat}_{cfg.seed}_{aff}.png", affordance=aff, n_points=3000
        )
        lines.append(f"![{cat} {aff}](objects/{png.name})")
    gallery = draw_gallery(objects, out / "gallery.png")
    lines[2:2] = [f"![library]({gallery.name})", "", catalog.format_markdown(), ""]
    index = write_text(out / "README.md", "\n".join(lines) + "\n")
    print(catalog.format_text())
    print(f"\n{len(objects)} categories built and drawn in {time.perf_counter() - start:.1f} s")
    print(f"report: {index}")
    return index
