"""The ``affsim`` command line.

Each subcommand parses its arguments into a frozen dataclass and calls an
importable ``run(cfg)``; nothing here does work of its own.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path

from affsim import vocab
from affsim.library_cli import add_import_parser, add_objects_library_args
from affsim.ray_backend import BACKENDS, RayUnavailable


@dataclass(frozen=True)
class ObjectsConfig:
    """``affsim objects``."""

    categories: tuple[str, ...]  # categories to list (all by default)
    markdown: bool  # print the README's Markdown table instead of text
    library: Path | None = None  # list this object library's objects instead


@dataclass(frozen=True)
class ShowConfig:
    """``affsim show``."""

    category: str  # category to draw (with library: the object's id)
    seed: int  # object seed
    affordance: str | None  # highlight this region; None colours by part
    out: Path  # PNG path
    points: int  # points to sample
    soft: bool  # colour by soft labels
    library: Path | None = None  # draw object `category` of this library (affsim import)

    def __post_init__(self) -> None:
        if self.points <= 0:
            raise ValueError(f"--points must be positive, got {self.points}")
        if self.seed < 0:
            raise ValueError(f"--seed must be non-negative, got {self.seed}")


def run_objects(cfg: ObjectsConfig) -> str:
    from affsim import catalog

    if getattr(cfg, "library", None) is not None:
        from affsim.library_cli import format_library

        return format_library(cfg.library)
    cats = tuple(vocab.canonical_category(c) for c in cfg.categories) or vocab.CATEGORIES
    return catalog.format_markdown(cats) if cfg.markdown else catalog.format_text(cats)


def run_show(cfg: ShowConfig) -> Path:
    from affsim.library_cli import load_shown
    from affsim.viz import draw_object

    obj = load_shown(cfg.category, cfg.seed, cfg.library)
    return draw_object(obj, cfg.out, affordance=cfg.affordance, n_points=cfg.points, soft=cfg.soft)


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """States every default, except where the help already says it or a flag is off by default."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        off = action.default is None or action.default is False  # 0 is a default to state
        if "default" in text.lower() or off or action.default is argparse.SUPPRESS:
            return text
        return super()._get_help_string(action)


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("affsim")
    except Exception:  # not installed (a source checkout on sys.path)
        from affsim import __version__

        return __version__


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="affsim",
        description="affsim: a MuJoCo + Gymnasium benchmark for language-driven 3D affordance models.",
        formatter_class=_HelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"affsim {_version()}")
    p.add_argument(
        "--debug",
        action="store_true",
        help="show the full traceback of an error (also after a subcommand)",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    o = sub.add_parser("objects", help="list categories, parts and affordances")
    o.add_argument("categories", nargs="*", help="categories to list (default: all 23)")
    o.add_argument("--markdown", action="store_true", help="print a Markdown table")
    add_objects_library_args(o)

    s = sub.add_parser("show", help="draw an object's point cloud coloured by region")
    s.add_argument(
        "category", help=f"one of: {', '.join(vocab.CATEGORIES)} (with --library: an object id)"
    )
    s.add_argument("--library", type=Path, default=None, help="draw an object of this library")
    s.add_argument("--seed", type=int, default=0, help="object seed")
    s.add_argument(
        "--affordance", default=None, help="highlight this region (default: colour by part)"
    )
    s.add_argument(
        "-o", "--out", type=Path, default=None, help="PNG path (default: CATEGORY_SEED.png)"
    )
    s.add_argument("--points", type=int, default=4096, help="points to sample")
    s.add_argument("--soft", action="store_true", help="colour by soft labels")

    _add_dataset_parser(sub)
    add_import_parser(sub)

    g = sub.add_parser(
        "gallery",
        help="draw one object of every category (a contact sheet and a picture per category)",
        description="Draws the procedural object library: one object of every category, a "
        "contact sheet and one region picture each, and the part-to-affordance table.  (The "
        "benchmark demo, with models and grasps, is `make demo`.)",
    )
    g.add_argument("--out", type=Path, default=Path("reports/gallery"), help="report folder")
    g.add_argument("--seed", type=int, default=0, help="object seed of every category")
    # The old name of `gallery`, kept working: it prints where the command went.
    d = sub.add_parser("demo", help="deprecated: the old name of `affsim gallery`")
    d.add_argument("--out", type=Path, default=Path("reports/gallery"), help="report folder")
    d.add_argument("--seed", type=int, default=0, help="object seed of every category")
    # Subcommands of other packages (envs: eval-policy), found by entry point so
    # that affsim itself never imports them (tests/test_layering.py).
    for ep in entry_points(group="affsim.commands"):
        ep.load()(sub)
    _finish(p, top=True)
    return p


def _finish(parser: argparse.ArgumentParser, top: bool = False) -> None:
    """Give every parser of the tree the defaults-stating formatter and ``--debug``."""
    parser.formatter_class = _HelpFormatter
    if not top and "--debug" not in parser._option_string_actions:
        # SUPPRESS: a subcommand's parse must not reset a --debug given before it
        parser.add_argument(
            "--debug",
            action="store_true",
            default=argparse.SUPPRESS,
            help="show the full traceback of an error",
        )
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in dict.fromkeys(action.choices.values()):
                _finish(child)


def _add_dataset_parser(sub) -> None:
    ds = sub.add_parser("dataset", help="build, inspect and convert IRAS/ROPS datasets")
    dsub = ds.add_subparsers(dest="dataset_command", required=True)
    b = dsub.add_parser("build", help="build a procedural dataset (resumes if interrupted)")
    b.add_argument(
        "--out", required=True, type=Path, help="dataset folder (an existing one is resumed)"
    )
    b.add_argument("--shapes-per-category", type=int, default=20, help="shapes per category")
    b.add_argument("--seed", type=int, default=0, help="seed of the shapes and views")
    b.add_argument("--views", default="full,partial", help="comma list of full, partial")
    b.add_argument("--categories", default="", help="comma list (default: all 23)")
    b.add_argument("--n-views", type=int, default=4, help="partial views per shape")
    b.add_argument("--points", type=int, default=2048, help="points per cloud")
    b.add_argument(
        "--workers", type=int, default=1, help="worker processes (with --backend ray: Ray CPUs)"
    )
    b.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local: processes on this machine; ray: shards as Ray tasks (pip install -e '.[ray]')",
    )
    b.add_argument(
        "--address",
        default=None,
        help="with --backend ray: a running cluster ('auto', 'ray://HOST:PORT'); "
        "default: start a local Ray with --workers CPUs",
    )
    i = dsub.add_parser("info", help="print a dataset's manifest summary")
    i.add_argument("root", type=Path, help="dataset folder")
    e = dsub.add_parser("export-affordancenet", help="write a split as a 3D AffordanceNet pickle")
    e.add_argument("root", type=Path, help="dataset folder")
    e.add_argument("--split", default="test", help="shape split: train, val or test")
    e.add_argument("--layout", default="affordancenet", help="affordancenet or openad")
    e.add_argument("-o", "--out", type=Path, required=True, help="pickle path to write")
    m = dsub.add_parser(
        "import-affordancenet", help="turn 3D AffordanceNet/OpenAD pickles into a dataset"
    )
    for split in ("train", "val", "test"):
        m.add_argument(
            f"--{split}", type=Path, help=f"pickle of the {split} split (give at least one split)"
        )
    m.add_argument("--out", type=Path, required=True, help="dataset folder to write")


def run_dataset(args: argparse.Namespace) -> str:
    """Dispatch ``affsim dataset ...``; returns what to print."""
    if args.dataset_command == "build":
        from affsim.dataset.build import BuildConfig, build

        cats = tuple(c for c in args.categories.split(",") if c) or vocab.CATEGORIES
        cfg = BuildConfig(
            out=str(args.out),
            shapes_per_category=args.shapes_per_category,
            seed=args.seed,
            views=tuple(v for v in args.views.split(",") if v),
            categories=cats,
            n_points=args.points,
            n_views=args.n_views,
            workers=args.workers,
            backend=args.backend,
            address=args.address,
        )
        res = build(cfg)
        return (
            f"{res.out}: {res.manifest['shapes_per_split']} shapes "
            f"({res.built_shards} shards built, {res.skipped_shards} already there) in {res.seconds:.1f} s"
        )
    if args.dataset_command == "info":
        import json

        from affsim.dataset.reader import load_manifest

        m = load_manifest(args.root)
        keep = (
            "source",
            "affsim_version",
            "seed",
            "views",
            "shapes_per_split",
            "shapes_per_category",
            "shapes_per_affordance",
        )
        return json.dumps({k: m[k] for k in keep}, indent=2)
    if args.dataset_command == "export-affordancenet":
        from affsim.dataset.convert import export_split

        return f"wrote {export_split(args.root, args.split, args.out, args.layout)}"
    from affsim.dataset.convert import import_pickles

    pickles = {s: getattr(args, s) for s in ("train", "val", "test") if getattr(args, s)}
    if not pickles:
        raise ValueError("give at least one of --train, --val, --test with a pickle path")
    m = import_pickles(pickles, args.out)
    return f"{args.out}: {m['shapes_per_split']} shapes imported"


# Errors that a bad argument causes (each names the problem and the fix): one line, exit 2.
USER_ERRORS = (
    ValueError,
    KeyError,
    LookupError,
    FileNotFoundError,
    FileExistsError,
    NotADirectoryError,
    IsADirectoryError,
    PermissionError,
    RayUnavailable,  # --backend ray without Ray or a cluster: the message names the fix
)


def _message(err: BaseException) -> str:
    text = err.args[0] if isinstance(err, KeyError) and err.args else str(err)
    return " ".join(str(text).split()) or type(err).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``affsim``; returns the exit status (2 for a bad argument, with a one-line message).

    ``--debug`` (before or after the subcommand) lets the exception through,
    traceback and all.
    """
    args = _parser().parse_args(argv)
    if getattr(args, "debug", False):
        return _dispatch(args)
    try:
        return _dispatch(args)
    except USER_ERRORS as err:
        print(f"affsim {args.command}: error: {_message(err)}", file=sys.stderr)
        return 2
    except Exception as err:  # a bug, not a bad argument: still one line, with the way to see more
        print(
            f"affsim {args.command}: unexpected {type(err).__name__}: {_message(err)} "
            "(run again with --debug for the traceback)",
            file=sys.stderr,
        )
        return 1


def _dispatch(args: argparse.Namespace) -> int:
    if args.command == "objects":
        print(run_objects(ObjectsConfig(tuple(args.categories), args.markdown, args.library)))
    elif args.command == "show":
        from affsim.library_cli import describe_object, load_shown

        name = args.category if args.library else vocab.canonical_category(args.category)
        out = args.out or Path(f"{name}_{args.seed}.png")
        cfg = ShowConfig(
            args.category, args.seed, args.affordance, out, args.points, args.soft, args.library
        )
        print(f"wrote {run_show(cfg)}")
        print(describe_object(load_shown(cfg.category, cfg.seed, cfg.library)))
    elif args.command == "dataset":
        print(run_dataset(args))
    elif args.command in ("gallery", "demo"):
        from affsim.gallery import GalleryConfig, run

        if args.command == "demo":
            print(
                "affsim demo is now `affsim gallery` (the benchmark demo is `make demo`)",
                file=sys.stderr,
            )
        run(GalleryConfig(out=args.out, seed=args.seed))
    elif getattr(args, "handler", None) is not None:  # an entry-point subcommand
        said = args.handler(args)
        if said:  # "" says nothing (the ranks > 0 of a torchrun training)
            print(said)
    return 0


if __name__ == "__main__":
    sys.exit(main())
