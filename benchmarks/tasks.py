"""Task suite: how each model's segmentation turns into touches, grasps, pulls and pushes that work.

Run: ``python -m affsim.benchmarks.tasks [--episodes 60] [--instruction-split paraphrase]
[--envs Open-v0,Push-v0] [--prior-data DIR] [--no-results]``.

Policies: Random, Oracle (ground-truth region -> planner), two informed
references driven through the same planner -- Whole object (every point) and
Category prior (:mod:`affsim.model.priors`: the asked affordance's labels on the
nearest training cloud of the same category) -- and the planner driven by
each trained model's scores (OpenAD-guided, 3D-ADLLM-guided).  The references
are *told* each episode's true category and asked affordance (the reset
``info``; :class:`affsim.envs.predictor.InformedPredictor`) and never read the
question, so a model that reads the question must beat them.  The prior's
training shapes are the ``train`` split of ``--prior-data``; by default, as in
the segmentation suite, the default 3D-ADLLM's recorded training dataset if it
is here and has every evaluated category, else a small seed-0 build under
``reports/data/`` (:func:`affsim.benchmarks.references.default_prior_data`).  Every
policy plays exactly the same episodes (episode ``i`` is ``reset(seed=i)``) on
held-out objects (the test object split) with held-out questions (by default
the held-out paraphrases, none of which is in training), on ``affsim/Touch-v1``,
``affsim/Grasp-v1``, ``affsim/Open-v0`` (grasp a handle, pull) and
``affsim/Push-v0`` (push a door leaf that starts ajar); ``--envs`` picks some
of them, and an env none of whose categories is evaluated is left out (on a
library, whose imported objects carry no joints, the default is Touch-v1 and
Grasp-v1).  The planner is the same for every policy, so
differences come from the segmentation alone.  Reported: success with a 95%
Wilson interval, per category and overall, and each policy's success as a
fraction of the oracle's (references and models alike).
"""

from __future__ import annotations

import argparse
import contextlib
from dataclasses import dataclass
from pathlib import Path

from affsim.benchmarks import references as shared
from affsim.benchmarks.references import CHECKPOINTS, trained_categories
from affsim.benchmarks.results import update_section
from affsim.io import write_json, write_text
from affsim.ray_backend import BACKENDS, check_backend, ray_session

# -v1: an episode whose asked region the view hides is redrawn, as the oracle benchmark
# draws (Open-v0 and Push-v0 draw so too).  Each env's task names its pairs (envs.config).
ENV_TASKS = {
    "affsim/Touch-v1": "touch",
    "affsim/Grasp-v1": "grasp",
    "affsim/Open-v0": "open",
    "affsim/Push-v0": "push",
}
ENV_IDS = tuple(ENV_TASKS)  # the suite's envs, in report order
# The envs of rigid objects: the default on a library (its imported objects carry no
# joints, so nothing on them opens or pushes) and the suite's envs before Open/Push.
RIGID_ENV_IDS = ("affsim/Touch-v1", "affsim/Grasp-v1")
MODEL_POLICIES = {"OpenAD-guided": "openad", "3D-ADLLM-guided": "adllm"}
# The informed references (told the true category and affordance), by their module:factory.
REFERENCE_POLICIES = {
    "Whole object": "affsim.benchmarks.references:whole_object",
    "Category prior": "affsim.benchmarks.references:category_prior",
}


def _predictor(folder: str, checkpoints: str):
    from affsim.model.predictor import AffordancePredictor

    return AffordancePredictor.from_checkpoint(Path(checkpoints) / folder)


def adllm(checkpoints: str = str(CHECKPOINTS)):
    """The trained default 3D-ADLLM (a ``module:factory`` for envs.evaluate)."""
    return _predictor("adllm", checkpoints)


def openad(checkpoints: str = str(CHECKPOINTS)):
    """The trained default OpenAD-style baseline."""
    return _predictor("openad", checkpoints)


@dataclass(frozen=True)
class TasksConfig:
    episodes: int = 60  # episodes per (env, policy)
    instruction_split: str = "paraphrase"  # held-out questions
    seed: int = 0
    out: str = "reports/tasks"
    env_kwargs: tuple[tuple[str, object], ...] = ()  # further env kwargs (e.g. n_cameras)
    results: bool = True  # write the RESULTS.md section
    prior_data: str = ""  # the category prior's training dataset; "" = default_prior_data
    categories: tuple[str, ...] = ()  # () = the categories the default 3D-ADLLM was trained on
    checkpoints: str = str(CHECKPOINTS)  # the folder holding the trained defaults
    # an object library (affsim import) to play on instead of the procedural objects
    objects: str = ""
    split: str = "test"  # object split ("all" with objects: every object of the library)
    # vector-env workers per evaluation (they plan; a model scores in this process),
    # or Ray CPUs; the records are the same for any number and either backend
    workers: int = 1
    backend: str = "local"  # "local" or "ray" (one Ray session for the whole suite)
    address: str | None = None  # ray: a running cluster ("auto", "ray://..."); None: start one
    # the envs to run ("affsim/Open-v0" or "Open-v0"), of ENV_IDS; () = every one that
    # has an evaluated category (on a library: RIGID_ENV_IDS)
    envs: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.episodes, int) or self.episodes < 1:
            raise ValueError(f"episodes must be a positive integer, got {self.episodes!r}")
        if isinstance(self.envs, str):
            raise ValueError(f"envs must be a list of env ids, got the string {self.envs!r}")
        envs = tuple(e if "/" in e else f"affsim/{e}" for e in self.envs)
        bad = [e for e, full in zip(self.envs, envs, strict=True) if full not in ENV_TASKS]
        if bad:
            raise ValueError(
                f"envs {bad} are not envs of the task suite; valid: {', '.join(ENV_IDS)}"
            )
        object.__setattr__(self, "envs", tuple(dict.fromkeys(envs)))
        check_backend(self.backend, self.address, self.workers)
        if self.split == "all" and not self.objects:
            raise ValueError("split 'all' needs objects (a library); procedural splits are train/val/test")


def library_categories(objects: str) -> tuple[str, ...]:
    """The categories of a library's objects (affsim.library), first-seen order."""
    from affsim.library import library_entries

    return tuple(dict.fromkeys(e.category for e in library_entries(objects)))


def env_categories(cfg: TasksConfig) -> dict[str, list[str]]:
    """Each env's evaluated categories: the task's own among those asked for (or trained on).

    The envs are ``cfg.envs``, or every one of :data:`ENV_IDS` with an evaluated
    category.  On a library, every category of its objects (the env decides
    which of their affordances each task may ask), on ``cfg.envs`` or
    :data:`RIGID_ENV_IDS`.

    Raises:
        ValueError: an env of ``cfg.envs`` has none of the evaluated categories.
    """
    from affsim.envs.config import TASK_PAIRS

    if cfg.objects:
        cats = list(cfg.categories or library_categories(cfg.objects))
        return dict.fromkeys(cfg.envs or RIGID_ENV_IDS, cats)

    wanted = set(cfg.categories or trained_categories(cfg.checkpoints))
    out = {e: sorted(set(TASK_PAIRS[ENV_TASKS[e]]) & wanted) for e in cfg.envs or ENV_IDS}
    empty = [e for e, cats in out.items() if not cats]
    if cfg.envs and empty:
        raise ValueError(
            f"{', '.join(empty)}: none of the categories {sorted(wanted)} has this env's task; "
            f"its categories: {', '.join(TASK_PAIRS[ENV_TASKS[empty[0]]])}"
        )
    # an env with no evaluated category would draw every one of its own: left out
    return {e: cats for e, cats in out.items() if cats}


def resolve_prior_data(cfg: TasksConfig) -> Path:
    """``cfg.prior_data`` if given, else the segmentation suite's default prior dataset.

    The default asks for the evaluated categories and, like the segmentation
    suite, the real shapes' (when they are here), so both suites' Category
    prior rows carry labels from the same dataset (and it is built once).
    """
    categories = cfg.categories or (library_categories(cfg.objects) if cfg.objects else ())
    return shared.resolve_prior_data(
        cfg.prior_data,
        categories,
        checkpoints=cfg.checkpoints,
        real_dir=shared.default_real_dir(),
    )


def policies(cfg: TasksConfig, prior_data: Path | None) -> dict[str, tuple[str, str | None, dict]]:
    """Row name -> (eval-policy policy, predictor ``module:factory``, factory kwargs).

    ``prior_data`` None drops the category prior (a library category it has no
    training shapes of).
    """
    rows: dict[str, tuple[str, str | None, dict]] = {
        "Random": ("random", None, {}),
        "Oracle": ("oracle", None, {}),
        "Whole object": ("predictor", REFERENCE_POLICIES["Whole object"], {}),
    }
    if prior_data is not None:
        rows["Category prior"] = (
            "predictor",
            REFERENCE_POLICIES["Category prior"],
            {"data": str(prior_data)},
        )
    for name, folder in MODEL_POLICIES.items():
        if (Path(cfg.checkpoints) / folder / "config.json").exists():
            rows[name] = (
                "predictor",
                f"affsim.benchmarks.tasks:{folder}",
                {"checkpoints": str(cfg.checkpoints)},
            )
    return rows


def _evaluate_rows(cfg: TasksConfig, rows: dict, categories: dict, out: Path) -> dict:
    """Every policy row on every env: success, interval, per category, ratio to the oracle."""
    from affsim.envs.eval_config import EvalConfig
    from affsim.envs.evaluate import run as evaluate

    result: dict[str, dict] = {}
    for env_id in categories:
        result[env_id] = {}
        for name, (policy, predictor, kwargs) in rows.items():
            r = evaluate(
                EvalConfig(
                    env=env_id,
                    policy=policy,
                    episodes=cfg.episodes,
                    split=cfg.split,
                    seed=cfg.seed,
                    predictor=predictor,
                    predictor_kwargs=kwargs,
                    env_kwargs={
                        "instruction_split": cfg.instruction_split,
                        "categories": categories[env_id],
                        **({"objects": cfg.objects} if cfg.objects else {}),
                        **dict(cfg.env_kwargs),
                    },
                    out=str(out / f"{env_id.split('/')[-1]}_{name}.json"),
                    workers=cfg.workers,
                    backend=cfg.backend,
                    address=cfg.address,
                    overwrite=True,  # a rerun of the suite replaces its own results
                )
            )
            result[env_id][name] = {
                k: r.summary[k]
                for k in ("success_rate", "ci95", "successes", "episodes", "per_category")
            }
            result[env_id][name]["informed"] = r.summary["informed"]
        oracle = result[env_id]["Oracle"]["success_rate"]
        for row in result[env_id].values():
            row["ratio_to_oracle"] = row["success_rate"] / oracle if oracle else None
    return result


def run(cfg: TasksConfig) -> dict:
    from affsim import vocab

    categories = env_categories(cfg)
    unknown = sorted({c for cs in categories.values() for c in cs if not vocab.is_known_category(c)})
    # the prior carries labels from procedural training shapes: none of a new category
    prior_data = None if unknown else resolve_prior_data(cfg)
    if unknown:
        print(f"tasks: no Category prior row: no training shapes of {', '.join(unknown)}")
    rows = policies(cfg, prior_data)
    out = Path(cfg.out)
    session = contextlib.nullcontext()
    if cfg.backend == "ray":  # one Ray start-up for every evaluation of the suite
        session = ray_session(cfg.workers, cfg.address)
    with session:
        result = _evaluate_rows(cfg, rows, categories, out)
    doc = {
        "episodes": cfg.episodes,
        "instruction_split": cfg.instruction_split,
        "split": cfg.split,
        "objects": cfg.objects,
        "prior_data": "" if prior_data is None else str(prior_data),
        "envs": result,
    }
    write_json(out / "tasks.json", doc)
    md = to_markdown(doc)
    write_text(out / "tasks.md", md)
    if cfg.results and not cfg.objects:  # RESULTS records the procedural suite
        names = [e.split("/")[-1] for e in cfg.envs]
        envs = f" --envs {','.join(names)}" if cfg.envs else ""
        # A run on some envs writes its own section, and leaves the full suite's be.
        name, title = ("tasks", "") if not cfg.envs else ("tasks-" + "-".join(names), f" ({', '.join(names)})")
        update_section(
            name,
            f"Task suite: success of segmentation-guided policies{title}",
            f"python -m affsim.benchmarks.tasks --episodes {cfg.episodes} --instruction-split "
            f"{cfg.instruction_split}{envs}",
            md,
        )
    return doc


def to_markdown(doc: dict) -> str:
    where = (
        f"Objects of the library `{doc['objects']}` ({doc['split']} split)"
        if doc.get("objects")
        else f"Held-out objects ({doc.get('split', 'test')} split)"
    )
    lines = [
        f"{where}, {doc['instruction_split']} questions, "
        f"{doc['episodes']} episodes per policy (the same episodes for every policy).",
        "",
    ]
    # in row order, once each
    informed = list(
        dict.fromkeys(
            n for rows in doc["envs"].values() for n, r in rows.items() if r.get("informed")
        )
    )
    if informed:
        lines += [
            f"{' and '.join(informed)} "
            + ("is an informed reference" if len(informed) == 1 else "are informed references")
            + ": told each episode's true category and asked affordance, not its question, "
            "and driven through the same planner."
            + (
                "  Category prior: the asked affordance's labels on the nearest training cloud "
                "of the same category"
                + (f" (training shapes from `{doc['prior_data']}`)." if doc.get("prior_data") else ".")
                if "Category prior" in informed
                else ""
            ),
            "",
        ]
    for env_id, rows in doc["envs"].items():
        lines += [
            f"**{env_id}**",
            "",
            "| Policy | success | 95% CI | vs oracle |",
            "|---|---|---|---|",
        ]
        for name, r in rows.items():
            lo, hi = r["ci95"]
            ratio = "" if r["ratio_to_oracle"] is None else f"{r['ratio_to_oracle']:.2f}"
            lines.append(
                f"| {name} | {100 * r['success_rate']:.1f}% ({r['successes']}/{r['episodes']}) | {100 * lo:.1f}-{100 * hi:.1f} | {ratio} |"
            )
        cats = sorted({c for r in rows.values() for c in r["per_category"]})
        lines += ["", "| Category | " + " | ".join(rows) + " |", "|---" * (len(rows) + 1) + "|"]
        for c in cats:
            cells = []
            for r in rows.values():
                pc = r["per_category"].get(c)
                cells.append(f"{pc['successes']}/{pc['episodes']}" if pc else "-")
            lines.append(f"| {c} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=TasksConfig.episodes)
    p.add_argument("--instruction-split", default=TasksConfig.instruction_split)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=TasksConfig.out)
    p.add_argument(
        "--prior-data",
        default=TasksConfig.prior_data,
        help="the category prior's training dataset (its train split); default: the default "
        "3D-ADLLM's training data if it has every category, else a small seed-0 build",
    )
    p.add_argument(
        "--categories", default="", help="comma list (default: the 3D-ADLLM's training categories)"
    )
    p.add_argument(
        "--objects",
        default="",
        help="play on this object library (affsim import ... --out LIB) instead of the procedural "
        "objects; use --split all for every object, and --instruction-split closed or open for a "
        "category outside the 23 (it has no paraphrases)",
    )
    p.add_argument("--split", default="test", help="object split: train, val, test (or all with --objects)")
    p.add_argument(
        "--workers",
        type=int,
        default=TasksConfig.workers,
        help="vector-env workers per evaluation (the same records for any number)",
    )
    p.add_argument("--backend", choices=BACKENDS, default="local", help="where episodes run")
    p.add_argument("--address", default=None, help="--backend ray: a running cluster (auto, ray://...)")
    p.add_argument(
        "--envs",
        default="",
        help=f"comma list of envs to run, of {', '.join(e.split('/')[-1] for e in ENV_IDS)} "
        "(default: every one with an evaluated category; on a library Touch-v1 and Grasp-v1)",
    )
    p.add_argument("--no-results", action="store_true", help="do not write benchmarks/RESULTS.md")
    a = p.parse_args(argv)
    doc = run(
        TasksConfig(
            a.episodes,
            a.instruction_split,
            a.seed,
            a.out,
            results=not a.no_results,
            prior_data=a.prior_data,
            categories=tuple(c for c in a.categories.split(",") if c),
            objects=a.objects,
            split=a.split,
            workers=a.workers,
            backend=a.backend,
            address=a.address,
            envs=tuple(e for e in a.envs.split(",") if e),
        )
    )
    print(to_markdown(doc))


if __name__ == "__main__":
    main()
