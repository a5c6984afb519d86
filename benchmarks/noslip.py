"""MuJoCo's noslip post-solve: what each setting costs and whether a held mug slips.

Run: ``python -m affsim.benchmarks.noslip [--seeds N] [--settings 0,1,2,4]``.

For each ``noslip_iterations`` setting the same mugs (seeds 0..N-1) are
grasped by the handle and held 3 s (:func:`affsim.benchmarks.sim.hold_slip`),
and the physics steps per second of a grasp and of raw ``mj_step`` on the held
state are timed (:func:`affsim.benchmarks.sim.step_rates`), all in one run so
the costs compare as ratios.  The slip bound is
``affsim.sim.physics.HOLD_SLIP_BOUND``.  The measurement only: the default
(``PhysicsConfig.noslip_iterations``) is not changed here, since every
episode's physics, and every recorded success rate, would change with it.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace

import numpy as np

from affsim.benchmarks.results import update_section
from affsim.benchmarks.sim import hold_slip, step_rates
from affsim.objects import make_object
from affsim.sim.physics import HOLD_SLIP_BOUND, PhysicsConfig
from affsim.sim.scene import Scene, SceneConfig

COMMAND = "python -m affsim.benchmarks.noslip"


@dataclass(frozen=True)
class NoslipRow:
    """One setting: slips (m) and pivots (deg) of the mugs held, and step rates."""

    iterations: int
    held: int  # mugs lifted and held of the seeds tried
    tried: int
    max_slip: float
    mean_slip: float
    max_pivot: float
    grasp_steps_per_s: float
    raw_steps_per_s: float


def scene_config(iterations: int) -> SceneConfig:
    """The default scene with ``iterations`` noslip iterations."""
    return SceneConfig(physics=replace(PhysicsConfig(), noslip_iterations=iterations))


def measure(settings: list[int], seeds: int, repeats: int) -> list[NoslipRow]:
    """Hold slip over ``seeds`` mugs per setting; step rates as the median of
    ``repeats`` rounds that take the settings in turn (so load drifts hit all)."""
    rates: dict[int, list[tuple[float, float]]] = {k: [] for k in settings}
    for _ in range(repeats):
        for k in settings:
            rates[k].append(step_rates(Scene(make_object("Mug", 0), scene_config(k))))
    rows = []
    for k in settings:
        slips = [s for s in hold_slip(range(seeds), scene_config(k)) if np.isfinite(s[0])]
        d = np.array([s for s, _ in slips]) if slips else np.array([np.nan])
        a = np.array([p for _, p in slips]) if slips else np.array([np.nan])
        raw, inside = np.median(np.array(rates[k]), axis=0)
        rows.append(
            NoslipRow(
                k,
                len(slips),
                seeds,
                float(d.max()),
                float(d.mean()),
                float(a.max()),
                float(inside),
                float(raw),
            )
        )
    return rows


def report(rows: list[NoslipRow]) -> str:
    """The table, with step costs relative to the current default's."""
    base = next((r for r in rows if r.iterations == PhysicsConfig().noslip_iterations), rows[0])
    lines = [
        f"Mugs grasped by the handle and held 3 s (seeds 0-{rows[0].tried - 1}); slip bound "
        f"{HOLD_SLIP_BOUND} m; default noslip_iterations = {PhysicsConfig().noslip_iterations}. "
        "Step cost is the default's steps/s over this setting's (inside a grasp; raw mj_step "
        "on the held state), medians of rounds that take the settings in turn.",
        "",
        "| noslip iterations | held | max slip (m) | mean slip (m) | max pivot (deg) | within bound "
        "| grasp steps/s | cost vs default | raw mj_step steps/s | cost vs default |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ok = "yes" if r.held == r.tried and r.max_slip <= HOLD_SLIP_BOUND else "no"
        lines.append(
            f"| {r.iterations} | {r.held}/{r.tried} | {r.max_slip:.5f} | {r.mean_slip:.5f} "
            f"| {r.max_pivot:.1f} | {ok} | {r.grasp_steps_per_s:.0f} "
            f"| {base.grasp_steps_per_s / r.grasp_steps_per_s:.2f}x | {r.raw_steps_per_s:.0f} "
            f"| {base.raw_steps_per_s / r.raw_steps_per_s:.2f}x |"
        )
    within = [r for r in rows if r.held == r.tried and r.max_slip <= HOLD_SLIP_BOUND]
    if within:
        best = max(within, key=lambda r: r.grasp_steps_per_s)
        lines += [
            "",
            f"Cheapest setting within the bound on these mugs: {best.iterations} iterations "
            f"({base.grasp_steps_per_s / best.grasp_steps_per_s:.2f}x the default's cost per "
            "grasp step). The default is not changed by this benchmark: a handle-held mug is "
            "one case, and every episode's physics and recorded success rate would change, so "
            "a switch needs the oracle and task suites rerun with it.",
        ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10, help="mugs per setting")
    p.add_argument("--settings", default="0,1,2,4", help="comma list of noslip_iterations")
    p.add_argument("--repeats", type=int, default=5, help="timing rounds (median)")
    p.add_argument("--no-results", action="store_true", help="do not write RESULTS.md")
    args = p.parse_args(argv)
    if args.seeds < 1 or args.repeats < 1:
        p.error("--seeds and --repeats must be >= 1")
    try:
        settings = [int(x) for x in args.settings.split(",") if x.strip()]
    except ValueError:
        p.error(f"--settings must be a comma list of whole numbers, got {args.settings!r}")
    if not settings or min(settings) < 0:
        p.error("--settings needs at least one value, each >= 0")
    rows = measure(settings, args.seeds, args.repeats)
    body = report(rows)
    print(body)
    if not args.no_results:
        update_section(
            "noslip",
            "Noslip iterations: cost and hold slip",
            f"{COMMAND} --seeds {args.seeds} --settings {args.settings} --repeats {args.repeats}",
            body,
        )


if __name__ == "__main__":
    main()
