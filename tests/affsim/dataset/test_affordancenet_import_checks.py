"""Imported 3D AffordanceNet/OpenAD pickle content is validated, with errors that say the fix."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

from affsim.cli import main
from affsim.dataset import affordancenet as an
from affsim.dataset.convert import import_pickles

N = 8


def _write(path: Path, coordinate: object = None, label: object = None, **extra) -> Path:
    xyz = np.zeros((N, 3), np.float32) if coordinate is None else coordinate
    lab = {"grasp": np.ones(N, np.float32)} if label is None else label
    shape = {
        "shape_id": "s0",
        "semantic class": "Mug",
        "affordance": ["grasp"],
        "full_shape": {"coordinate": xyz, "label": lab},
        **extra,
    }
    path.write_bytes(pickle.dumps([shape], protocol=4))
    return path


def _bad_coordinates() -> dict[str, np.ndarray]:
    nan, inf = np.zeros((N, 3), np.float32), np.zeros((N, 3), np.float32)
    nan[2, 1] = np.nan
    inf[5, 0] = -np.inf
    return {"nan": nan, "inf": inf, "overflow": np.full((N, 3), 1e300)}


@pytest.mark.parametrize("case", ["nan", "inf", "overflow"])
def test_non_finite_coordinates_are_refused(tmp_path: Path, case: str) -> None:
    path = _write(tmp_path / "x.pkl", coordinate=_bad_coordinates()[case])
    with pytest.raises(ValueError, match=r"s0.*'coordinate'.*(NaN|inf)"):
        an.read_pickle(path)
    with pytest.raises(ValueError, match="'coordinate'"):
        import_pickles({"train": path}, tmp_path / "out")


def test_a_cloud_without_points_is_refused(tmp_path: Path) -> None:
    path = _write(tmp_path / "x.pkl", coordinate=np.zeros((0, 3), np.float32), label={})
    with pytest.raises(ValueError, match="'coordinate' has no points"):
        an.read_pickle(path)


@pytest.mark.parametrize("value", [-3.0, np.nan, np.inf, 1.5])
def test_soft_labels_outside_0_1_are_refused(tmp_path: Path, value: float) -> None:
    lab = np.ones(N, np.float32)
    lab[3] = value
    path = _write(tmp_path / "x.pkl", label={"grasp": lab})
    with pytest.raises(ValueError, match=r"s0.*label 'grasp'.*\[0, 1\]"):
        an.read_pickle(path)


@pytest.mark.parametrize("value", [1.7, np.nan, -1, 19, np.inf])
def test_openad_label_indices_must_be_whole_and_in_range(tmp_path: Path, value: float) -> None:
    idx = np.ones(N, np.float64)
    idx[4] = value
    path = _write(tmp_path / "x.pkl", label=idx)
    with pytest.raises(ValueError, match=r"s0.*OpenAD label ind"):
        an.read_pickle(path)


def test_whole_float_and_int_openad_indices_still_read(tmp_path: Path) -> None:
    for idx in (np.full(N, 1.0), np.full(N, 1, np.int64), [1] * N):
        (shape,) = an.read_pickle(_write(tmp_path / "x.pkl", label=idx))
        assert shape.full.labels[:, 0].all() and shape.full.labels[:, 1:].sum() == 0


def test_non_numeric_labels_and_coordinates_are_clear_errors(tmp_path: Path) -> None:
    path = _write(tmp_path / "x.pkl", label=["a"] * N)
    with pytest.raises(ValueError, match="OpenAD label ind"):
        an.read_pickle(path)
    path = _write(tmp_path / "x.pkl", label={"grasp": ["x"] * N})
    with pytest.raises(ValueError, match="label 'grasp'"):
        an.read_pickle(path)
    path = _write(tmp_path / "x.pkl", coordinate=[["a", "b", "c"]] * N)
    with pytest.raises(ValueError, match="'coordinate'"):
        an.read_pickle(path)


def test_an_empty_file_is_refused_at_import(tmp_path: Path) -> None:
    path = tmp_path / "empty.pkl"
    path.write_bytes(pickle.dumps([], protocol=4))
    with pytest.raises(ValueError, match="no shapes"):
        an.read_pickle(path)
    with pytest.raises(ValueError, match="no shapes"):
        import_pickles({"train": path}, tmp_path / "out")
    assert not (tmp_path / "out" / "manifest.json").exists()


def test_affordance_and_partial_fields_are_checked(tmp_path: Path) -> None:
    path = _write(tmp_path / "x.pkl", affordance="grasp")
    with pytest.raises(ValueError, match="'affordance' must be a list"):
        an.read_pickle(path)
    path = _write(tmp_path / "x.pkl", partial=[1, 2])
    with pytest.raises(ValueError, match="'partial' must be a dict"):
        an.read_pickle(path)


def test_cli_import_reports_bad_content(tmp_path: Path, capsys) -> None:
    path = _write(tmp_path / "x.pkl", coordinate=_bad_coordinates()["nan"])
    assert (
        main(
            ["dataset", "import-affordancenet", "--train", str(path), "--out", str(tmp_path / "o")]
        )
        == 2
    )
    assert "'coordinate'" in capsys.readouterr().err
    bad = tmp_path / "evil.pkl"
    bad.write_bytes(b"cos\nsystem\n(S'echo hi'\ntR.")
    assert (
        main(["dataset", "import-affordancenet", "--train", str(bad), "--out", str(tmp_path / "o")])
        == 2
    )
    assert "refusing to unpickle os.system" in capsys.readouterr().err
