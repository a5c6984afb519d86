"""eval-policy throughput: the local backend against Ray with 1 and 2 workers.

Run: ``python -m affsim.benchmarks.ray_scaling [--episodes 40]``.

Oracle policy, default kwargs, test split, the same seeds in every mode:
``local`` (one process), ``ray 1`` and ``ray 2`` (``--backend ray --workers
N``: a local Ray started by the run).  Episodes per second are
``affsim eval-policy``'s own figure (the run's whole loop, Ray's start-up and
the workers' first env included, as a user sees it).  The records of every
mode are compared.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

from affsim.benchmarks.results import update_section
from affsim.envs.evaluate import EvalConfig, run

ENV_IDS = ("affsim/Touch-v1", "affsim/Grasp-v1")
MODES = (("local", "local", 1), ("ray 1", "ray", 1), ("ray 2", "ray", 2))


def measure(
    env_id: str, episodes: int, out: Path, env_kwargs: dict | None = None
) -> tuple[dict[str, float], bool]:
    """Episodes/s per mode and whether every mode gave the same records
    (``env_kwargs``: tests' smaller clouds; the CLI keeps the defaults)."""
    rates, records = {}, []
    for name, backend, workers in MODES:
        r = run(
            EvalConfig(
                env=env_id,
                policy="oracle",
                episodes=episodes,
                backend=backend,
                workers=workers,
                progress=False,
                overwrite=True,
                env_kwargs=dict(env_kwargs or {}),
                out=str(out / f"{env_id.split('/')[-1]}_{name.replace(' ', '')}.json"),
            )
        )
        rates[name] = float(r.summary["episodes_per_second"])
        records.append(r.records)
        print(f"{env_id} {name}: {rates[name]:.2f} episodes/s", flush=True)
    return rates, all(rec == records[0] for rec in records)


def report(episodes: int, rows: dict, load: float) -> str:
    lines = [
        "| env | local (episodes/s) | ray 1 | ray 2 | ray 1 / local | ray 2 / ray 1 | same records |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    for env_id, (rates, same) in rows.items():
        lines.append(
            f"| {env_id} | {rates['local']:.2f} | {rates['ray 1']:.2f} | {rates['ray 2']:.2f} | "
            f"{rates['ray 1'] / rates['local']:.2f}x | {rates['ray 2'] / rates['ray 1']:.2f}x | "
            f"{'yes' if same else 'NO'} |"
        )
    return (
        f"Oracle policy, default kwargs, test split, {episodes} episodes per mode (seeds "
        f"0..{episodes - 1}); episodes/s as eval-policy reports it (Ray's start-up included); "
        f"load average at the start {load:.2f} ({os.cpu_count()} cores).\n\n" + "\n".join(lines)
    )


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=40, help="episodes per env and mode")
    p.add_argument("--no-results", action="store_true", help="do not touch RESULTS.md")
    a = p.parse_args(argv)
    if a.episodes < 1:
        p.error(f"--episodes must be >= 1, got {a.episodes}")
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        rows = {e: measure(e, a.episodes, Path(tmp)) for e in ENV_IDS}
    body = report(a.episodes, rows, load)
    print(body)
    if not a.no_results:
        command = f"python -m affsim.benchmarks.ray_scaling --episodes {a.episodes}"
        update_section("ray-scaling", "Ray backend: eval-policy throughput", command, body)


if __name__ == "__main__":
    main()
