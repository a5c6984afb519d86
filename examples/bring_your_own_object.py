"""Bring your own object: import a labelled mesh, look at it, grasp it with the oracle and a model.

    python examples/bring_your_own_object.py [WORK_DIR] [--episodes N]

Nothing is downloaded: the mesh is a kettle made of primitives
(affsim.importers.example_mesh) with a per-face label sidecar.  The same from
the command line:

    affsim import WORK/src/kettle.obj --labels WORK/src/kettle.labels.json \\
        --category Kettle --mass 0.8 --out WORK/lib --check
    affsim objects --library WORK/lib
    affsim show kettle --library WORK/lib --affordance grasp -o kettle.png
    affsim eval-policy --env affsim/Grasp-v1 --split all --episodes 10 \\
        --env-kwargs '{"objects": "WORK/lib", "affordances": ["grasp"]}'
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from affsim.envs.evaluate import evaluate_policy
from affsim.importers import load_labeled_mesh
from affsim.importers.example_mesh import write_kettle
from affsim.library import write_object
from affsim.library_cli import describe_object
from affsim.viz import draw_object


def main(work: Path, episodes: int, model: str | None) -> dict[str, float]:
    # 1. a mesh and its label sidecar (yours: any mesh trimesh reads, and a JSON/npz sidecar)
    mesh, labels = write_kettle(work / "src")
    # 2. import it: any category name; mass in kg (a new category is otherwise a thin shell)
    kettle = load_labeled_mesh(mesh, labels, category="Kettle", units="m", mass=0.8)
    lib = work / "lib"
    write_object(lib, kettle, "kettle", replace=True)
    # 3. look at it
    print(describe_object(kettle))
    print("drew", draw_object(kettle, work / "kettle_grasp.png", affordance="grasp"))
    # 4. the oracle (the true region -> the grasp planner) and a model in Grasp-v1
    env_kwargs = {"objects": str(lib), "affordances": ["grasp"]}
    common = dict(split="all", episodes=episodes, env_kwargs=env_kwargs, progress=False)
    rates = {}
    oracle = evaluate_policy("affsim/Grasp-v1", out=str(work / "oracle.json"), **common)
    rates["oracle"] = oracle.summary["success_rate"]
    if model is not None:
        guided = evaluate_policy(
            "affsim/Grasp-v1", predictor=model, out=str(work / "model.json"), **common
        )
        rates[model] = guided.summary["success_rate"]
    for name, rate in rates.items():
        print(f"{name}: grasped the kettle's handle in {rate:.0%} of {episodes} episodes")
    return rates


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("work", nargs="?", type=Path, default=None, help="folder (default: temp)")
    parser.add_argument("--episodes", type=int, default=10, help="episodes per policy")
    parser.add_argument(
        "--model",
        default="affsim.benchmarks.tasks:adllm",
        help="MODULE:FACTORY of a Predictor (default: the trained 3D-ADLLM); 'none' skips it",
    )
    args = parser.parse_args()
    model = None if args.model == "none" else args.model
    if args.work is None:
        with tempfile.TemporaryDirectory() as tmp:
            main(Path(tmp), args.episodes, model)
    else:
        main(args.work, args.episodes, model)
