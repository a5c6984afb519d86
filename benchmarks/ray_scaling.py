"""eval-policy throughput: the local backend against Ray with 1 and 2 workers, on one node and two.

Run: ``python -m affsim.benchmarks.ray_scaling [--episodes 120]``.

Oracle policy, default kwargs, test split, the same seeds in every mode:

- ``local``: one process;
- ``ray 1`` and ``ray 2`` (cold): ``--backend ray --workers N`` as a user
  runs it, a local Ray started by the run (its start-up included);
- ``ray 1 warm`` and ``ray 2 warm``: the same evaluation in a Ray session
  that is already open (a task suite's second evaluation, a cluster that is
  up), after a one-episode warm-up of the workers; each evaluation still
  builds its env and policy in the workers;
- ``2 nodes warm``: two Ray nodes of one CPU each on this machine (Ray's
  ``cluster_utils.Cluster``: a head and a second raylet, as ``ray start
  --head`` and ``ray start --address`` would start them), joined by address.

Episodes per second are ``affsim eval-policy``'s own figure (the run's whole
loop).  The records of every mode are compared.  Beside them, ``affsim
dataset build`` in one process, in a local pool of 2 and on a Ray of 2 CPUs
that the build starts (shapes per second, the folders' bytes compared).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import tempfile
from collections.abc import Iterator
from pathlib import Path

from affsim.benchmarks.results import update_section
from affsim.dataset.build import BuildConfig, build
from affsim.envs.evaluate import EvalConfig, run

ENV_IDS = ("affsim/Touch-v1", "affsim/Grasp-v1")
# name -> (backend, workers, layout): layout None = the run starts its own Ray
MODES = {
    "local": ("local", 1, None),
    "ray 1": ("ray", 1, None),
    "ray 2": ("ray", 2, None),
    "ray 1 warm": ("ray", 1, "1 node"),
    "ray 2 warm": ("ray", 2, "1 node"),
    "2 nodes warm": ("ray", 2, "2 nodes"),
}


@contextlib.contextmanager
def _layout(layout: str | None, workers: int) -> Iterator[str | None]:
    """An open Ray for the mode (None: none, the evaluation starts its own);
    yields the address to join (None: the session already open here)."""
    if layout is None:
        yield None
        return
    import ray
    from ray.cluster_utils import Cluster

    if layout == "1 node":
        ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False)
        try:
            yield None
        finally:
            ray.shutdown()
        return
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    try:
        for _ in range(workers - 1):
            cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        yield cluster.address
    finally:
        ray.shutdown()
        cluster.shutdown()


def _evaluate(
    env_id: str, episodes: int, out: Path, env_kwargs: dict | None, mode: dict, seed: int = 0
):
    return run(
        EvalConfig(
            env=env_id,
            policy="oracle",
            episodes=episodes,
            seed=seed,
            progress=False,
            overwrite=True,
            env_kwargs=dict(env_kwargs or {}),
            out=str(out),
            **mode,
        )
    )


def measure(
    env_id: str,
    episodes: int,
    out: Path,
    env_kwargs: dict | None = None,
    modes: tuple[str, ...] = tuple(MODES),
) -> tuple[dict[str, float], bool]:
    """Episodes/s per mode and whether every mode gave the same records
    (``env_kwargs``: tests' smaller clouds; the CLI keeps the defaults)."""
    rates, records = {}, []
    for name in modes:
        backend, workers, layout = MODES[name]
        with _layout(layout, workers) as address:
            mode = {"backend": backend, "workers": workers, "address": address}
            if layout is not None:  # the workers' processes start and import affsim
                _evaluate(env_id, workers, out / "warmup.json", env_kwargs, mode)
            tag = f"{env_id.split('/')[-1]}_{name.replace(' ', '')}.json"
            r = _evaluate(env_id, episodes, out / tag, env_kwargs, mode)
        rates[name] = float(r.summary["episodes_per_second"])
        records.append(r.records)
        print(f"{env_id} {name}: {rates[name]:.2f} episodes/s", flush=True)
    return rates, all(rec == records[0] for rec in records)


def overhead(
    env_id: str, episodes: int, rounds: int, out: Path, env_kwargs: dict | None = None
) -> tuple[list[tuple[float, float]], bool]:
    """Local against one warm Ray worker, interleaved: ``rounds`` rounds of
    ``episodes`` episodes each (round r: seeds r * episodes onward), local
    first in even rounds and Ray first in odd ones, so that a drift of this
    shared machine's speed falls on both.  Returns (local, ray) episodes/s
    per round and whether every round's records agree."""
    pairs, same = [], True
    warm = {"backend": "ray", "workers": 1, "address": None}
    with _layout("1 node", 1):
        _evaluate(env_id, 1, out / "warmup.json", env_kwargs, warm)
        for r in range(rounds):
            got = {}
            for name in ("local", "ray") if r % 2 == 0 else ("ray", "local"):
                mode = warm if name == "ray" else {"backend": "local", "workers": 1}
                tag = out / f"overhead_{name}.json"
                got[name] = _evaluate(env_id, episodes, tag, env_kwargs, mode, seed=r * episodes)
            same &= got["local"].records == got["ray"].records
            pairs.append(
                tuple(float(got[m].summary["episodes_per_second"]) for m in ("local", "ray"))
            )
            print(
                f"{env_id} round {r}: local {pairs[-1][0]:.2f}, ray {pairs[-1][1]:.2f}", flush=True
            )
    return pairs, same


def overhead_report(episodes: int, rows: dict, load: float) -> str:
    lines = [
        "| env | rounds | local (episodes/s, per round) | warm Ray, 1 worker | ray / local per round "
        "| median | same records |",
        "|---|---:|---|---|---|---:|---|",
    ]
    for env_id, (pairs, same) in rows.items():
        median = statistics.median(b / a for a, b in pairs)
        lines.append(
            f"| {env_id} | {len(pairs)} | {', '.join(f'{a:.2f}' for a, _ in pairs)} | "
            f"{', '.join(f'{b:.2f}' for _, b in pairs)} | "
            f"{', '.join(f'{b / a:.2f}x' for a, b in pairs)} | {median:.2f}x | "
            f"{'yes' if same else 'NO'} |"
        )
    return (
        f"Oracle policy, default kwargs, test split; each round is {episodes} episodes run "
        "locally in one process and in a Ray of one CPU that is already up (after a "
        "one-episode warm-up), the two alternating which goes first, so that a drift of "
        "this shared machine's speed falls on both.  Ray's start-up is not in these figures: "
        "a local Ray took 2.8-4.0 s to start here and 0.3 s to run its first task (measured "
        f"2026-12-25).  Load average at the start {load:.2f} ({os.cpu_count()} cores).\n\n"
        + "\n".join(lines)
    )


# (name, backend, workers, layout): as MODES
DATASET_MODES = (
    ("1 process", "local", 1, None),
    ("pool of 2", "local", 2, None),
    ("ray 2", "ray", 2, None),
    ("ray 2 warm", "ray", 2, "1 node"),
)


def _tree(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


def dataset_rates(
    shapes_per_category: int, out: Path, categories: tuple[str, ...] | None = None
) -> tuple[dict[str, float], bool]:
    """Shapes/s of ``affsim dataset build`` per mode, and whether the folders are
    byte-identical (``categories``: tests' few; the CLI builds all 23)."""
    rates, trees = {}, []
    for name, backend, workers, layout in DATASET_MODES:
        cfg = BuildConfig(
            out=str(out / name.replace(" ", "")),
            shapes_per_category=shapes_per_category,
            **({"categories": categories} if categories else {}),
            backend=backend,
            workers=workers,
        )
        with _layout(layout, workers):
            res = build(cfg, progress=False)
        rates[name] = sum(res.manifest["shapes_per_split"].values()) / res.seconds
        trees.append(_tree(Path(cfg.out)))
        print(f"dataset {name}: {rates[name]:.2f} shapes/s", flush=True)
    return rates, all(t == trees[0] for t in trees)


def dataset_report(shapes_per_category: int, rates: dict[str, float], same: bool) -> str:
    names = [m[0] for m in DATASET_MODES]
    return (
        f"`affsim dataset build`, default settings, {shapes_per_category} shape(s) per category "
        "(all 23), shapes per second over the whole build (*ray 2*: the build starts Ray, its "
        "start-up included; *ray 2 warm*: a Ray already up):\n\n"
        "| " + " | ".join(names) + " | pool / 1 | ray 2 / 1 | same bytes |\n"
        "|" + "---:|" * (len(names) + 2) + "---|\n"
        "| "
        + " | ".join(f"{rates[n]:.2f}" for n in names)
        + f" | {rates['pool of 2'] / rates['1 process']:.2f}x"
        + f" | {rates['ray 2'] / rates['1 process']:.2f}x | {'yes' if same else 'NO'} |"
    )


def report(episodes: int, rows: dict, load: float) -> str:
    names = list(next(iter(rows.values()))[0])
    ratios = [
        ("ray 1 / local", "ray 1", "local"),
        ("ray 2 / ray 1", "ray 2", "ray 1"),
        ("ray 1 warm / local", "ray 1 warm", "local"),
        ("ray 2 warm / ray 1 warm", "ray 2 warm", "ray 1 warm"),
        ("2 nodes / ray 1 warm", "2 nodes warm", "ray 1 warm"),
    ]
    ratios = [r for r in ratios if r[1] in names and r[2] in names]
    lines = [
        "| env | "
        + " | ".join(names)
        + " | "
        + " | ".join(r[0] for r in ratios)
        + " | same records |",
        "|---|" + "---:|" * (len(names) + len(ratios)) + "---|",
    ]
    for env_id, (rates, same) in rows.items():
        cells = [f"{rates[n]:.2f}" for n in names]
        cells += [f"{rates[a] / rates[b]:.2f}x" for _, a, b in ratios]
        lines.append(f"| {env_id} | " + " | ".join(cells) + f" | {'yes' if same else 'NO'} |")
    return (
        f"Oracle policy, default kwargs, test split, {episodes} episodes per mode (seeds "
        f"0..{episodes - 1}); episodes/s as eval-policy reports it.  Cold modes start their "
        "own Ray (start-up included); warm modes run in a Ray that is already up, after a "
        "one-episode warm-up; *2 nodes* is a head and a second raylet of one CPU each on this "
        f"machine.  Load average at the start {load:.2f} ({os.cpu_count()} cores).\n\n"
        + "\n".join(lines)
    )


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=120, help="episodes per env and mode")
    p.add_argument(
        "--envs",
        default=",".join(ENV_IDS),
        help="comma list of env ids (other than the default: a RESULTS section of their own)",
    )
    p.add_argument(
        "--dataset-shapes", type=int, default=2, help="shapes per category of the build (0: skip)"
    )
    p.add_argument(
        "--overhead-rounds",
        type=int,
        default=0,
        help="instead: local against one warm Ray worker in this many interleaved rounds of "
        "--episodes each (RESULTS section ray-overhead)",
    )
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    if a.episodes < 1:
        p.error(f"--episodes must be >= 1, got {a.episodes}")
    if a.overhead_rounds < 0:
        p.error(f"--overhead-rounds must be >= 0, got {a.overhead_rounds}")
    envs = tuple(e.strip() for e in a.envs.split(",") if e.strip())
    if not envs:
        p.error("--envs needs at least one env id")
    load = os.getloadavg()[0]
    if a.overhead_rounds:
        with tempfile.TemporaryDirectory() as tmp:
            rows = {e: overhead(e, a.episodes, a.overhead_rounds, Path(tmp)) for e in envs}
        body = overhead_report(a.episodes, rows, load)
        print(body)
        if not a.no_results:
            command = (
                f"python -m affsim.benchmarks.ray_scaling --overhead-rounds {a.overhead_rounds} "
                f"--episodes {a.episodes} --envs {','.join(envs)}"
            )
            title = "Ray backend: one worker against local, interleaved"
            update_section("ray-overhead", title, command, body)
        return
    with tempfile.TemporaryDirectory() as tmp:
        rows = {e: measure(e, a.episodes, Path(tmp)) for e in envs}
        dataset = dataset_rates(a.dataset_shapes, Path(tmp)) if a.dataset_shapes else None
    body = report(a.episodes, rows, load)
    if dataset is not None:
        body += "\n\n" + dataset_report(a.dataset_shapes, *dataset)
    print(body)
    if not a.no_results:
        command = f"python -m affsim.benchmarks.ray_scaling --episodes {a.episodes}"
        name, title = "ray-scaling", "Ray backend: eval-policy throughput"
        if envs != ENV_IDS:
            command += f" --envs {','.join(envs)}"
            name += "-" + "-".join(e.split("/")[-1] for e in envs)
            title += f" ({', '.join(envs)})"
        command += f" --dataset-shapes {a.dataset_shapes}"
        update_section(name, title, command, body)


if __name__ == "__main__":
    main()
