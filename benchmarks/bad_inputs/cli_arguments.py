"""The "CLI arguments" group: bad ``affsim`` command lines (eval-policy, dataset,
train, eval-seg, import, show, objects), each run as its own ``affsim`` process."""

from __future__ import annotations

import os
import pickle
import shutil
from pathlib import Path

from affsim.benchmarks.bad_inputs.base import Case, Reduce, add_case
from affsim.benchmarks.bad_inputs.meshes import mesh_file, parts_doc, sidecar, two_part

# A cheap training command (the tiny LLM, 1 step): each case changes one argument
# (argparse keeps the last of a repeated option).
TRAIN = (
    "train", "--data", "{fixtures}/dataset", "--out", "{work}/run", "--llm", "tiny", "--no-rops",
    "--steps", "1", "--batch-size", "2", "--views", "full", "--val-items", "2",
    "--point-groups", "8", "--point-group-size", "16", "--point-encoder-dim", "32",
    "--point-encoder-depth", "1", "--points", "256", "--threads", "1", "--backbone-overrides",
    '{"dims": [16, 32], "strides": [1, 4], "blocks": 1, "k": 8, "out_dim": 16}',
)  # fmt: skip
CLI_CASES: list[tuple[str, tuple[str, ...]]] = [
    ("no subcommand", ()),
    ("unknown subcommand", ("frobnicate",)),
    (
        "eval-policy unknown env version",
        ("eval-policy", "--env", "affsim/Grasp-v9", "--episodes", "1"),
    ),
    (
        "eval-policy Grasp-v1 (released after the v0 ids)",
        ("eval-policy", "--env", "affsim/Grasp-v1", "--episodes", "1"),
    ),
    ("eval-policy unknown env", ("eval-policy", "--env", "Pong-v5", "--episodes", "1")),
    (
        "eval-policy GraspControl-v0",
        ("eval-policy", "--env", "affsim/GraspControl-v0", "--episodes", "1"),
    ),
    ("eval-policy --episodes abc", ("eval-policy", "--episodes", "abc")),
    ("eval-policy --episodes 0", ("eval-policy", "--episodes", "0")),
    ("eval-policy --episodes -5", ("eval-policy", "--episodes", "-5")),
    ("eval-policy --workers 0", ("eval-policy", "--workers", "0", "--episodes", "1")),
    ("eval-policy --split dev", ("eval-policy", "--split", "dev", "--episodes", "1")),
    (
        "eval-policy --categories Spaceship",
        ("eval-policy", "--categories", "Spaceship", "--episodes", "1"),
    ),
    (
        "eval-policy --env-kwargs bad JSON",
        ("eval-policy", "--env-kwargs", "{n_points", "--episodes", "1"),
    ),
    ("eval-policy --env-kwargs a list", ("eval-policy", "--env-kwargs", "[1]", "--episodes", "1")),
    (
        "eval-policy --env-kwargs unknown",
        ("eval-policy", "--env-kwargs", '{"foo": 1}', "--episodes", "1"),
    ),
    ("eval-policy --policy bogus", ("eval-policy", "--policy", "bogus")),
    (
        "eval-policy unimportable predictor",
        ("eval-policy", "--predictor", "no_such_module_xyz:Factory", "--episodes", "1"),
    ),
    (
        "eval-policy predictor without factory",
        ("eval-policy", "--predictor", "json:NoSuchFactory", "--episodes", "1"),
    ),
    (
        "eval-policy predictor not a predictor",
        ("eval-policy", "--predictor", "json:JSONDecoder", "--episodes", "1"),
    ),
    (
        "eval-policy predictor file missing",
        ("eval-policy", "--predictor", "./missing_pred.py:F", "--episodes", "1"),
    ),
    (
        "eval-policy --predictor-kwargs bad JSON",
        (
            "eval-policy",
            "--predictor",
            "json:JSONDecoder",
            "--predictor-kwargs",
            "{x",
            "--episodes",
            "1",
        ),
    ),
    (
        "eval-policy --resume without a run",
        ("eval-policy", "--resume", "--episodes", "1", "-o", "{work}/none.json"),
    ),
    (
        "dataset build --shapes-per-category 0",
        ("dataset", "build", "--out", "{work}/ds", "--shapes-per-category", "0"),
    ),
    (
        "dataset build --shapes-per-category x",
        ("dataset", "build", "--out", "{work}/ds", "--shapes-per-category", "x"),
    ),
    (
        "dataset build --categories Spaceship",
        ("dataset", "build", "--out", "{work}/ds", "--categories", "Spaceship"),
    ),
    ("dataset build --views foo", ("dataset", "build", "--out", "{work}/ds", "--views", "foo")),
    ("dataset build --points -1", ("dataset", "build", "--out", "{work}/ds", "--points", "-1")),
    ("dataset build --workers 0", ("dataset", "build", "--out", "{work}/ds", "--workers", "0")),
    (
        "dataset build --out is a file",
        (
            "dataset",
            "build",
            "--out",
            "{work}/afile",
            "--shapes-per-category",
            "1",
            "--categories",
            "Mug",
        ),
    ),
    ("dataset build without --out", ("dataset", "build")),
    ("dataset info missing folder", ("dataset", "info", "{work}/missing")),
    (
        "dataset export missing folder",
        ("dataset", "export-affordancenet", "{work}/missing", "-o", "{work}/x.pkl"),
    ),
    (
        "dataset export --split dev",
        (
            "dataset",
            "export-affordancenet",
            "{fixtures}/dataset",
            "--split",
            "dev",
            "-o",
            "{work}/x.pkl",
        ),
    ),
    (
        "dataset import unsafe pickle",
        ("dataset", "import-affordancenet", "--test", "{work}/evil.pkl", "--out", "{work}/imp"),
    ),
    (
        "dataset import missing pickle",
        ("dataset", "import-affordancenet", "--test", "{work}/none.pkl", "--out", "{work}/imp"),
    ),
    ("dataset import no split", ("dataset", "import-affordancenet", "--out", "{work}/imp")),
    ("train missing dataset folder", (*TRAIN, "--data", "{work}/missing")),
    ("train --steps abc", (*TRAIN, "--steps", "abc")),
    ("train --steps 0", (*TRAIN, "--steps", "0")),
    ("train --llm missing folder", (*TRAIN, "--llm", "{work}/nollm")),
    ("train --stage bogus", (*TRAIN, "--stage", "bogus")),
    ("train --backbone-overrides bad JSON", (*TRAIN, "--backbone-overrides", "{x")),
    ("train --lr nan", (*TRAIN, "--lr", "nan")),
    ("train --batch-size 0", (*TRAIN, "--batch-size", "0")),
    ("train --out holds another run", (*TRAIN, "--out", "{work}/existing_run", "--lr", "0.1")),
    (
        "eval-seg missing checkpoint",
        ("eval-seg", "--checkpoint", "{work}/missing", "--data", "{fixtures}/dataset"),
    ),
    (
        "eval-seg missing dataset folder",
        ("eval-seg", "--checkpoint", "{fixtures}/run/checkpoint", "--data", "{work}/missing"),
    ),
    (
        "eval-seg --threshold nan",
        (
            "eval-seg",
            "--checkpoint",
            "{fixtures}/run/checkpoint",
            "--data",
            "{fixtures}/dataset",
            "--threshold",
            "nan",
        ),
    ),
    (
        "import missing mesh",
        (
            "import",
            "{work}/none.ply",
            "--labels",
            "{work}/l.json",
            "--category",
            "Mug",
            "--out",
            "{work}/lib",
        ),
    ),
    (
        "import garbage mesh",
        (
            "import",
            "{work}/garbage.ply",
            "--labels",
            "{work}/good.labels.json",
            "--category",
            "Mug",
            "--out",
            "{work}/lib",
            "--collision",
            "hull",
        ),
    ),
    (
        "import sidecar not JSON",
        (
            "import",
            "{work}/good.ply",
            "--labels",
            "{work}/bad.labels.json",
            "--category",
            "Mug",
            "--out",
            "{work}/lib",
            "--collision",
            "hull",
        ),
    ),
    (
        "import --scale -1",
        (
            "import",
            "{work}/good.ply",
            "--labels",
            "{work}/good.labels.json",
            "--category",
            "Mug",
            "--out",
            "{work}/lib",
            "--scale",
            "-1",
            "--collision",
            "hull",
        ),
    ),
    (
        "import --mass nan",
        (
            "import",
            "{work}/good.ply",
            "--labels",
            "{work}/good.labels.json",
            "--category",
            "Mug",
            "--out",
            "{work}/lib",
            "--mass",
            "nan",
            "--collision",
            "hull",
        ),
    ),
    (
        "import --out is a file",
        (
            "import",
            "{work}/good.ply",
            "--labels",
            "{work}/good.labels.json",
            "--category",
            "Mug",
            "--out",
            "{work}/afile",
            "--collision",
            "hull",
        ),
    ),
    ("show unknown category", ("show", "Spaceship")),
    ("show --points abc", ("show", "Mug", "--points", "abc")),
    ("objects unknown category", ("objects", "Spaceship")),
]
# Valid after all: what they do instead is checked on stdout.
CLI_OK = {
    # Nothing to resume: the run starts from episode 0 and writes every record.
    "eval-policy --resume without a run": r"wrote .*none\.json",
    # affsim/Grasp-v1 is a registered id now (it was the probe's unknown version).
    "eval-policy Grasp-v1 (released after the v0 ids)": r"wrote .*Grasp-v1",
}


def add_cases() -> None:
    """Add the CLI arguments cases to ``CASES``."""
    for _label, _argv in CLI_CASES:
        add_case(
            Case(
                f"affsim {_label}", "CLI arguments", None, argv=_argv, ok_stdout=CLI_OK.get(_label)
            )
        )


def prepare_cli_work(work: Path, fixtures: Path) -> None:
    """The files the CLI cases name (``{work}/...``), written into a case's work folder."""
    (work / "afile").write_text("not a folder\n")
    if (fixtures / "run").exists():
        shutil.copytree(fixtures / "run", work / "existing_run")
    (work / "evil.pkl").write_bytes(pickle.dumps([Reduce(os.system, ("true",))]))
    (work / "garbage.ply").write_bytes(os.urandom(4096))
    v, f, _ = two_part()
    mesh_file(work, v, f, "good.ply")
    sidecar(work, parts_doc(), "good.labels.json")
    sidecar(work, "{not json", "bad.labels.json")
