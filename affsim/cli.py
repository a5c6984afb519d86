"""The ``affsim`` command line.

Each subcommand parses its arguments into a frozen dataclass and calls an
importable ``run(cfg)``; nothing here does work of its own.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from affsim import vocab


@dataclass(frozen=True)
class ObjectsConfig:
    """``affsim objects``."""

    categories: tuple[str, ...]  # categories to list (all by default)
    markdown: bool  # print the README's Markdown table instead of text


@dataclass(frozen=True)
class ShowConfig:
    """``affsim show``."""

    category: str  # category to draw
    seed: int  # object seed
    affordance: str | None  # highlight this region; None colours by part
    out: Path  # PNG path
    points: int  # points to sample
    soft: bool  # colour by soft labels

    def __post_init__(self) -> None:
        if self.points <= 0:
            raise ValueError(f"--points must be positive, got {self.points}")
        if self.seed < 0:
            raise ValueError(f"--seed must be non-negative, got {self.seed}")


def run_objects(cfg: ObjectsConfig) -> str:
    from affsim import catalog

    cats = tuple(vocab.canonical_category(c) for c in cfg.categories) or vocab.CATEGORIES
    return catalog.format_markdown(cats) if cfg.markdown else catalog.format_text(cats)


def run_show(cfg: ShowConfig) -> Path:
    from affsim.objects import make_object
    from affsim.viz import draw_object

    obj = make_object(cfg.category, cfg.seed)
    return draw_object(obj, cfg.out, affordance=cfg.affordance, n_points=cfg.points, soft=cfg.soft)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="affsim", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    o = sub.add_parser("objects", help="list categories, parts and affordances")
    o.add_argument("categories", nargs="*", help="categories to list (default: all 23)")
    o.add_argument("--markdown", action="store_true", help="print a Markdown table")

    s = sub.add_parser("show", help="draw an object's point cloud coloured by region")
    s.add_argument("category", help=f"one of: {', '.join(vocab.CATEGORIES)}")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument(
        "--affordance", default=None, help="highlight this region (default: colour by part)"
    )
    s.add_argument(
        "-o", "--out", type=Path, default=None, help="PNG path (default: CATEGORY_SEED.png)"
    )
    s.add_argument("--points", type=int, default=4096)
    s.add_argument("--soft", action="store_true", help="colour by soft labels")

    d = sub.add_parser("demo", help="the main job on the embedded defaults")
    d.add_argument("--out", type=Path, default=Path("reports/demo"))
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "objects":
            print(run_objects(ObjectsConfig(tuple(args.categories), args.markdown)))
        elif args.command == "show":
            out = args.out or Path(f"{vocab.canonical_category(args.category)}_{args.seed}.png")
            cfg = ShowConfig(args.category, args.seed, args.affordance, out, args.points, args.soft)
            print(f"wrote {run_show(cfg)}")
        elif args.command == "demo":
            from affsim.demo import DemoConfig, run

            run(DemoConfig(out=args.out))
    except (ValueError, KeyError) as err:
        print(f"affsim {args.command}: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
