"""The training record of the default checkpoints, as a RESULTS.md section.

Run: ``python -m affsim.benchmarks.trained_defaults RUN_DIR [RUN_DIR ...]`` on the run
folders of ``affsim train`` (each holds ``checkpoint/config.json`` and
``metrics.jsonl``).  It reads what the runs logged; it trains nothing.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from affsim.benchmarks.results import update_section


def summarise(run: Path) -> dict:
    """Steps, samples, settings and validation curve of one run folder."""
    config = json.loads((run / "checkpoint" / "config.json").read_text())
    tc = config["train_config"]
    rows = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines() if x.strip()]
    val = [r for r in rows if "val_miou_i" in r]
    train_rows = [r for r in rows if "loss" in r]
    last = train_rows[-1]
    return {
        "wall_s": last.get("wall_s"),
        "overlap": [
            (r["step"], r["val_overlap"], r["val_overlap_gt"]) for r in val if "val_overlap" in r
        ],
        "run": run.name,
        "kind": config["kind"] + (" (dense-only)" if tc.get("dense_only") else ""),
        "dense": [(r["step"], r["val_dense_miou_c"]) for r in val if "val_dense_miou_c" in r],
        "step": config["step"],
        # items seen; with several prompts per cloud an upper bound (a cloud
        # may have fewer items than prompts_per_cloud)
        "samples": config["step"] * tc["batch_size"] * tc.get("prompts_per_cloud", 1),
        # a dense-only run asks no question: it sees dense_clouds clouds a step
        "clouds": config["step"] * tc.get("dense_clouds", 0) if tc.get("dense_only") else None,
        "llm_layers": tc.get("llm_layers") if config["kind"] == "adllm" else None,
        "backbone": config["model_config"].get("backbone")
        or config["model_config"].get("segmenter", {}).get("backbone"),
        "final_loss": last["loss"],
        "val": [(r["step"], r["val_miou_i"], r.get("val_miou_c")) for r in val],
    }


def to_markdown(runs: list[dict]) -> str:
    lines = [
        "| run | kind | steps (items) | wall time | backbone | LLM layers | final train loss | val mIoU^i / mIoU^c by step |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in runs:
        curve = "; ".join(
            f"{s}: {100 * i:.1f}" + (f" / {100 * c:.1f}" if c is not None else "")
            for s, i, c in r["val"]
        )
        wall = f"{r['wall_s'] / 60:.0f} min" if r.get("wall_s") else ""
        seen = f"{r['clouds']} clouds" if r.get("clouds") else r["samples"]
        lines.append(
            f"| {r['run']} | {r['kind']} | {r['step']} ({seen}) | {wall} | {r['backbone']} | "
            f"{r['llm_layers'] or ''} | {r['final_loss']:.3f} | {curve} |"
        )
    sens = [r for r in runs if r.get("overlap")]
    if sens:
        lines += [
            "",
            "Question sensitivity during training (validation): mean IoU between the masks "
            "predicted for two affordances of one shape, beside the ground truth's "
            "(100 = the question is ignored).",
            "",
            "| run | predicted / ground-truth overlap by step |",
            "|---|---|",
        ]
        for r in sens:
            curve = "; ".join(f"{s}: {100 * o:.1f} / {100 * g:.1f}" for s, o, g in r["overlap"])
            lines.append(f"| {r['run']} | {curve} |")
    dense = [r for r in runs if r.get("dense")]
    if dense:
        lines += [
            "",
            "The dense label head alone (validation): its map of the asked affordance, "
            "thresholded at 0.5, before any question is read (mIoU^c).",
            "",
            "| run | dense-head mIoU^c by step |",
            "|---|---|",
        ]
        for r in dense:
            curve = "; ".join(f"{s}: {100 * c:.1f}" for s, c in r["dense"])
            lines.append(f"| {r['run']} | {curve} |")
    return "\n".join(lines)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--note", default="", help="text under the table")
    a = p.parse_args(argv)
    runs = [summarise(r) for r in a.runs]
    md = to_markdown(runs) + ("\n\n" + a.note if a.note else "")
    update_section(
        "trained-defaults",
        "Trained defaults: training record",
        "python -m affsim.benchmarks.trained_defaults " + " ".join(str(r) for r in a.runs),
        md,
    )
    print(md)


if __name__ == "__main__":
    main()
