"""Shared test settings and the markers' honesty check.

Settings: headless rendering, no network, one thread per xdist worker.

Markers (registered in pyproject.toml; ``--strict-markers`` refuses others):
``slow`` (over ~10 s on 2 cores; ``make test-fast`` skips them), ``subprocess``
(starts a process: a CLI run, a vector env's workers, a child interpreter)
and ``real_llm`` (loads a causal LM's weights from disk: SmolLM2, e.g. through
the default 3D-ADLLM, or a model folder).  The last two are checked, not trusted: a test that starts a
process or loads the real LLM without its marker fails, so ``-m "not
subprocess"`` really selects in-process tests.
"""

from __future__ import annotations

import importlib.abc
import multiprocessing.process
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from affsim.io import cache_dir

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

if os.environ.get("PYTEST_XDIST_WORKER"):
    # `make test` runs one worker per core: a worker that also starts a thread
    # per core for torch's OpenMP pool or llvmpipe oversubscribes the machine,
    # and OpenMP's spinning threads then make a 4 s test take 80 s.  Set
    # before anything imports torch or opens a GL context; children inherit it.
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "LP_NUM_THREADS"):
        os.environ.setdefault(var, "1")

# What the running test did, counted by the wrappers below.
EVENTS: Counter[str] = Counter()


def _counted(event: str, fn):
    def wrapper(*args, **kwargs):
        EVENTS[event] += 1
        return fn(*args, **kwargs)

    wrapper.__wrapped__ = fn
    return wrapper


subprocess.Popen.__init__ = _counted("subprocess", subprocess.Popen.__init__)
multiprocessing.process.BaseProcess.start = _counted(
    "subprocess", multiprocessing.process.BaseProcess.start
)

_AUTO = "transformers.models.auto.modeling_auto"


class _CountRealLlmLoads(importlib.abc.MetaPathFinder):
    """Wraps AutoModelForCausalLM.from_pretrained once transformers defines it.

    The tiny backend builds its random Llama from a config; only real weights
    go through from_pretrained.  A post-import hook rather than an import
    here, so that tests which never touch transformers do not pay its ~4 s.
    """

    def find_spec(self, name, path, target=None):
        if name != _AUTO:
            return None
        sys.meta_path.remove(self)
        try:
            import importlib.util

            spec = importlib.util.find_spec(name)
        finally:
            sys.meta_path.insert(0, self)
        if spec is None or spec.loader is None:
            return spec
        run_module = spec.loader.exec_module

        def exec_module(module):
            run_module(module)
            cls = module.AutoModelForCausalLM
            cls.from_pretrained = classmethod(_counted("real_llm", cls.from_pretrained.__func__))
            sys.meta_path.remove(self)

        spec.loader.exec_module = exec_module
        return spec


if _AUTO not in sys.modules:
    sys.meta_path.insert(0, _CountRealLlmLoads())


# Files whose parametrised tests go to the xdist workers one parameter at a
# time (the library sweep: one unit per category, so the 23 families spread
# over the workers and each category's objects are still built once).
SPLIT_BY_PARAMETER = ("tests/affsim/objects/test_library.py",)


# Files that start Ray run one after another on one worker: `--address auto`
# (the "no cluster" tests) joins any Ray running on this machine, so a Ray
# another worker had up made those tests pass or fail by timing.
RAY_FILES = (
    "tests/affsim/dataset/test_dataset_ray.py",
    "tests/affsim/test_ray_backend.py",
    "tests/benchmarks/test_oracle_ray.py",
    "tests/benchmarks/test_ray_scaling.py",
    "tests/benchmarks/test_suites.py",
    "tests/envs/test_eval_ray.py",
)


def work_unit(nodeid: str) -> str:
    """The xdist work unit of a test: its file, or file and parameter for
    SPLIT_BY_PARAMETER, or one unit for all of RAY_FILES."""
    path = nodeid.split("::")[0]
    if path in RAY_FILES:
        return "ray"
    if path in SPLIT_BY_PARAMETER and nodeid.endswith("]"):
        return f"{path}[{nodeid.rsplit('[', 1)[1]}"
    return path


def pytest_xdist_make_scheduler(config, log):
    """``--dist loadfile``: a test file goes to one worker whole, so its module
    fixtures (a tiny dataset, a 4-step training run) are built once; the
    files in SPLIT_BY_PARAMETER go per parameter (:func:`work_unit`).
    (Not xdist's loadgroup: with pytest 9 its group suffix never reaches the
    node ids, and every test became its own unit.)"""
    if config.getvalue("dist") != "loadfile":
        return None
    from xdist.scheduler import LoadScopeScheduling

    class FileScheduling(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return work_unit(nodeid)

    return FileScheduling(config, log)


def pytest_collection_modifyitems(config, items):
    """Heaviest work units first, so that no long one starts last while the
    other worker idles (``make test`` passes --no-loadscope-reorder, which
    keeps this order): units with more slow tests first, then as collected.
    Every worker sorts the same collection the same way."""
    slow: Counter[str] = Counter()
    for item in items:
        slow[work_unit(item.nodeid)] += item.get_closest_marker("slow") is not None
    rank = {u: i for i, u in enumerate(dict.fromkeys(work_unit(it.nodeid) for it in items))}
    items.sort(key=lambda it: (-slow[work_unit(it.nodeid)], rank[work_unit(it.nodeid)]))


def pytest_sessionstart(session):
    """One-off work of a fresh machine, done before any test is counted:
    matplotlib's first import runs ``fc-list`` to build its font cache, which
    would charge whichever test plots first with two processes."""
    import matplotlib.font_manager  # noqa: F401


_BEFORE: dict[str, Counter[str]] = {}


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    _BEFORE[item.nodeid] = EVENTS.copy()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Fails (at teardown) a test that started a process or loaded the real LLM unmarked.

    Counts over setup, call and teardown, so a module fixture's work belongs
    to the first test that needs it (mark the module with ``pytestmark``).
    """
    outcome = yield
    report = outcome.get_result()
    if call.when != "teardown" or item.nodeid not in _BEFORE:
        return
    did = EVENTS - _BEFORE.pop(item.nodeid)
    missing = [m for m in ("subprocess", "real_llm") if did[m] and not item.get_closest_marker(m)]
    if missing and report.passed:
        report.outcome = "failed"
        report.longrepr = (
            f"UNMARKED {item.nodeid}: did {', '.join(f'{m} ({did[m]}x)' for m in missing)} "
            f"without the marker; add @pytest.mark.{missing[0]} (or pytestmark in its module)"
        )


@pytest.fixture(scope="session")
def session_cache_dir(tmp_path_factory) -> Path:
    """One affsim cache folder for the session: CoACD's pieces of a mesh are
    computed once, not once per test, and stay out of the user's ~/.cache.

    Its ``llm/`` is the user's LLM cache (a symlink), so SmolLM2's one-off
    GGUF conversion (~25 s) is not redone in every fresh folder.
    """
    root = tmp_path_factory.mktemp("affsim-cache")
    llm = cache_dir("llm")
    llm.mkdir(parents=True, exist_ok=True)
    (root / "llm").symlink_to(llm, target_is_directory=True)
    return root


@pytest.fixture
def shared_cache(session_cache_dir: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Points ``$AFFSIM_CACHE_DIR`` at the session's cache folder for one test."""
    monkeypatch.setenv("AFFSIM_CACHE_DIR", str(session_cache_dir))
    return session_cache_dir
