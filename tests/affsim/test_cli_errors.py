"""The affsim CLI: every bad argument is one line and exit 2 (a traceback only with --debug),
every flag of every subcommand has help and states its default, --version, the gallery."""

from __future__ import annotations

import argparse
import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

import affsim
from affsim.cli import _parser, main
from affsim.dataset.build import BuildConfig, build
from affsim.envs.registration import ENV_IDS
from affsim.envs.registration import ENVS as REGISTERED
from affsim.envs.registration import ONE_STEP_ENV_IDS as EVAL_ENV_IDS

SMALL = json.dumps({"categories": ["Mug", "Knife"], "n_points": 256, "n_cameras": 1})
ENV = {**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}


def _affsim(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    script = Path(sys.executable).with_name("affsim")
    return subprocess.run(
        [str(script), *args], cwd=cwd, env=ENV, capture_output=True, text=True, timeout=300
    )


def _one_line_error(capsys, *argv: str) -> str:
    """Run ``affsim ARGV``: exit 2 and one line on stderr, which is returned."""
    assert main(list(argv)) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert err.startswith(f"affsim {argv[0]}: error: "), err
    return err


def _walk(parser: argparse.ArgumentParser, path: str = "affsim"):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                yield from _walk(child, f"{path} {name}")


# ------------------------------------------------------------------ help, version


def test_every_flag_of_every_subcommand_has_help_and_states_its_default() -> None:
    parsers = list(_walk(_parser()))
    names = {p for p, _ in parsers}
    assert {"affsim eval-policy", "affsim eval-seg", "affsim train", "affsim gallery"} <= names
    assert "affsim dataset import-affordancenet" in names
    for path, parser in parsers:
        formatter = parser._get_formatter()
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                continue
            what = f"{path} {'/'.join(action.option_strings) or action.dest}"
            assert action.help and action.help.strip(), f"{what} has no help"
            default = action.default
            if default is None or default is False or default is argparse.SUPPRESS:
                continue
            if not action.option_strings:
                continue  # a positional's default is its nargs' business
            text = formatter._expand_help(action)
            assert "default" in text.lower(), f"{what}: help does not state the default {default!r}"


def test_help_shows_defaults(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["eval-policy", "--help"])
    assert exc.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "(default: 100)" in out and "(default: affsim/Grasp-v1)" in out


def test_env_help_lists_every_registered_id(capsys) -> None:
    assert tuple(REGISTERED) == ENV_IDS and set(EVAL_ENV_IDS) < set(ENV_IDS)
    with pytest.raises(SystemExit):
        main(["eval-policy", "--help"])
    out = "".join(capsys.readouterr().out.split())  # the help wraps anywhere
    for env_id in ENV_IDS:
        assert env_id in out


def test_both_evaluators_state_the_same_instruction_split_default(capsys) -> None:
    from affsim.envs.evaluate import EvalConfig
    from affsim.model.evaluation import EvalSegConfig

    helps = []
    for command in ("eval-policy", "eval-seg"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        out = " ".join(capsys.readouterr().out.split())
        start = out.index("--instruction-split INSTRUCTION_SPLIT questions")
        helps.append(out[start : out.index(")", start) + 1])
    assert helps[0] == helps[1] and "(default: closed" in helps[0]
    assert EvalConfig().make_kwargs()["instruction_split"] == "closed"
    assert EvalSegConfig(checkpoint="c", data="d").questions == "closed"
    assert EvalConfig(split="train").make_kwargs()["instruction_split"] == "train"
    assert EvalSegConfig(checkpoint="c", data="d", split="train").questions == "train"
    kept = EvalConfig(env_kwargs={"instruction_split": "open"}).make_kwargs()
    assert kept["instruction_split"] == "open"
    with pytest.raises(ValueError, match="differ"):
        EvalConfig(instruction_split="closed", env_kwargs={"instruction_split": "open"})


@pytest.mark.subprocess
def test_version(tmp_path: Path) -> None:
    done = _affsim("--version", cwd=tmp_path)
    assert done.returncode == 0 and done.stdout.strip() == f"affsim {affsim.__version__}"


# ------------------------------------------------------------------ bad arguments


def test_unknown_env_version_names_the_registered_ids(capsys) -> None:
    err = _one_line_error(capsys, "eval-policy", "--env", "affsim/Grasp-v9", "--episodes", "1")
    assert "'affsim/Grasp-v9' is not a registered env id" in err
    for env_id in ENV_IDS:
        assert env_id in err


def test_graspcontrol_in_eval_policy_says_why_and_what_to_use(capsys) -> None:
    err = _one_line_error(capsys, "eval-policy", "--env", "affsim/GraspControl-v0")
    assert "multi-step control env" in err and "--env affsim/Grasp-v1" in err
    assert "affsim.benchmarks.rl" in err


@pytest.mark.parametrize(
    ("kwargs", "says"),
    [
        ("{bad", "--env-kwargs is not valid JSON"),
        ("[1, 2]", "--env-kwargs must be a JSON object"),
        ('{"nope": 1}', "unknown affsim env kwargs ['nope']"),
        ('{"n_points": -5}', "n_points"),
    ],
)
def test_bad_env_kwargs(capsys, kwargs: str, says: str) -> None:
    err = _one_line_error(capsys, "eval-policy", "--env-kwargs", kwargs, "--episodes", "1")
    assert says in err
    assert "raised from the environment creator" not in err  # gymnasium's suffix is dropped


BROKEN = {
    "syntax.py": ("def Factory(:\n    pass\n", "loading ./syntax.py failed: SyntaxError"),
    "raises.py": (
        "def Factory():\n    raise RuntimeError('weights missing')\n",
        "calling ./raises.py:Factory failed: RuntimeError: weights missing",
    ),
    "dep.py": ("import no_such_dependency_xyz\nFactory = 1\n", "No module named 'no_such_"),
    "at_import.py": ("raise OSError('no GPU here')\n", "failed: OSError: no GPU here"),
    "wrong.py": ("def Factory():\n    return 3\n", "neither a Predictor nor an InformedPredictor"),
}


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_a_broken_predictor_file(capsys, tmp_path: Path, monkeypatch, name: str) -> None:
    source, says = BROKEN[name]
    (tmp_path / name).write_text(source)
    monkeypatch.chdir(tmp_path)
    argv = ["eval-policy", "--env", "affsim/Touch-v0", "--env-kwargs", SMALL, "--episodes", "1"]
    err = _one_line_error(capsys, *argv, "--predictor", f"./{name}:Factory")
    assert says in err
    assert not (tmp_path / "reports").exists()  # nothing written


def test_an_unimportable_predictor_module(capsys, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    err = _one_line_error(capsys, "eval-policy", "--predictor", "no_such_module_xyz:Factory")
    assert "no module named 'no_such_module_xyz'" in err and "./mypred.py:Factory" in err
    err = _one_line_error(capsys, "eval-policy", "--predictor", "./missing.py:Factory")
    assert "no file ./missing.py" in err
    err = _one_line_error(capsys, "eval-policy", "--predictor", "json:NoSuchFactory")
    assert "json has no 'NoSuchFactory'" in err


def test_a_module_beside_the_cwd_with_a_missing_dependency_is_named(
    capsys, tmp_path: Path, monkeypatch
) -> None:
    (tmp_path / "needsdep_xyz.py").write_text("import no_such_dependency_xyz\n")
    monkeypatch.chdir(tmp_path)
    try:
        err = _one_line_error(capsys, "eval-policy", "--predictor", "needsdep_xyz:Factory")
    finally:
        sys.modules.pop("needsdep_xyz", None)
        while str(tmp_path) in sys.path:
            sys.path.remove(str(tmp_path))
    # the dependency is what is missing, not the module
    assert "importing needsdep_xyz failed: No module named 'no_such_dependency_xyz'" in err


def test_missing_dataset_folder_and_checkpoint(capsys, tmp_path: Path) -> None:
    ckpt = Path(__file__).resolve().parents[2] / "model" / "checkpoints" / "adllm"
    missing = tmp_path / "no_dataset"
    err = _one_line_error(capsys, "eval-seg", "--checkpoint", str(ckpt), "--data", str(missing))
    assert f"--data {missing} is not a folder" in err and "affsim dataset build" in err
    err = _one_line_error(
        capsys, "eval-seg", "--checkpoint", str(tmp_path / "nope"), "--data", str(tmp_path)
    )
    assert "--checkpoint" in err and "does not exist" in err
    err = _one_line_error(capsys, "dataset", "info", str(missing))
    assert "manifest.json not found" in err
    train = ["train", "--stage", "rops", "--data", str(missing), "--out", str(tmp_path / "r")]
    err = _one_line_error(capsys, *train)
    assert f"{missing}/manifest.json not found" in err


class _Evil:
    def __reduce__(self):
        return (os.system, ("touch PWNED",))


@pytest.mark.slow
@pytest.mark.subprocess
def test_an_unsafe_pickle_is_refused_through_the_console_script(tmp_path: Path) -> None:
    evil = tmp_path / "evil.pkl"
    evil.write_bytes(pickle.dumps(_Evil()))
    (tmp_path / "junk.pkl").write_bytes(b"not a pickle at all")
    for path, says in ((evil, "refusing to unpickle posix.system"), (tmp_path / "junk.pkl", "")):
        done = _affsim(
            "dataset", "import-affordancenet", "--train", str(path), "--out", "ds", cwd=tmp_path
        )
        assert done.returncode == 2, done.stderr
        err = done.stderr.strip()
        assert "Traceback" not in err and len(err.splitlines()) == 1 and says in err, err
    assert not (tmp_path / "PWNED").exists() and not (tmp_path / "ds").exists()


def test_debug_shows_the_traceback(capsys) -> None:
    for argv in (
        ["--debug", "eval-policy", "--env", "affsim/Grasp-v9"],
        ["eval-policy", "--env", "affsim/Grasp-v9", "--debug"],
    ):
        with pytest.raises(ValueError, match="not a registered env id"):
            main(argv)


def test_an_unexpected_error_is_one_line_pointing_to_debug(capsys, monkeypatch) -> None:
    import affsim.cli as cli

    def boom(cfg):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(cli, "run_objects", boom)
    assert main(["objects"]) == 1
    err = capsys.readouterr().err.strip()
    assert (
        err
        == "affsim objects: unexpected ZeroDivisionError: a bug (run again with --debug for the traceback)"
    )


# ------------------------------------------------------------------ existing outputs


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli_ds")
    cfg = BuildConfig(
        out=str(out),
        shapes_per_category=1,
        categories=("Mug",),
        views=("full",),
        n_points=256,
        split_fractions=(0.0, 0.0, 1.0),
    )
    build(cfg, progress=False)
    return out


def test_eval_seg_refuses_to_overwrite_unless_told(
    capsys, data: Path, tmp_path: Path, monkeypatch
) -> None:
    monkeypatch.chdir(tmp_path)
    argv = [
        "eval-seg",
        "--data",
        str(data),
        "--predictor",
        "affsim.model.reference:RandomPredictor",
    ]
    assert main(argv) == 0
    out = tmp_path / "reports/eval-seg/affsim.model.reference.RandomPredictor_test.json"
    assert f"wrote {out.relative_to(tmp_path)}" in capsys.readouterr().out
    first = out.read_text()
    err = _one_line_error(capsys, "eval-seg", "--data", str(data), "--predictor", "not a spec")
    assert "MODULE:FACTORY" in err
    err = _one_line_error(capsys, *argv)
    assert f"{out.relative_to(tmp_path)} exists" in err and "--overwrite" in err
    assert out.read_text() == first
    assert main([*argv, "--overwrite"]) == 0


def test_eval_policy_refuses_to_overwrite_unless_told(capsys, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    argv = ["eval-policy", "--env", "affsim/Touch-v0", "--policy", "random", "--episodes", "1"]
    argv += ["--env-kwargs", SMALL, "--no-progress", "--seed", "3"]
    assert main(argv) == 0
    out = Path("reports/eval/Touch-v0_random_test_seed3.json")
    assert f"wrote {out}" in capsys.readouterr().out and out.with_suffix(".jsonl").exists()
    err = _one_line_error(capsys, *argv)
    assert f"{out} exists" in err and "--overwrite" in err and "--resume" in err
    assert main([*argv, "--overwrite"]) == 0
    assert main([*argv, "--resume"]) == 0  # a finished run resumes to itself
    assert "1 resumed from" in capsys.readouterr().out
    err = _one_line_error(capsys, *argv, "--resume", "--overwrite")
    assert "not both" in err


# ------------------------------------------------------------------ gallery


def test_gallery_and_the_deprecated_demo_alias(capsys, tmp_path: Path, monkeypatch) -> None:
    import affsim.gallery

    calls = []
    monkeypatch.setattr(affsim.gallery, "run", lambda cfg: calls.append(cfg))
    assert main(["gallery", "--out", str(tmp_path / "g"), "--seed", "2"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["demo", "--out", str(tmp_path / "d")]) == 0
    err = capsys.readouterr().err.strip()
    assert err == "affsim demo is now `affsim gallery` (the benchmark demo is `make demo`)"
    assert [(c.out, c.seed) for c in calls] == [(tmp_path / "g", 2), (tmp_path / "d", 0)]
    assert "make demo" not in (Path(affsim.gallery.__file__).read_text().split('"""')[1][:40])
