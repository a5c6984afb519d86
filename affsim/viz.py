"""Pictures of labelled objects: point clouds coloured by part or region.

matplotlib is imported lazily (Agg backend) so that importing affsim stays
cheap and headless.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from affsim import vocab
from affsim.io import atomic_path
from affsim.objects.labeled import LabeledObject, PointSample

# (elevation, azimuth) in degrees of the default viewpoints.
DEFAULT_VIEWS: tuple[tuple[float, float], ...] = ((25, -60), (25, 30), (25, 120), (70, -90))
REGION_COLOR = "#d62728"
BACKGROUND_COLOR = "#c7c7c7"


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _set_equal(ax, xyz: np.ndarray) -> None:
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2 * 1.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_axis_off()


def point_colors(
    obj: LabeledObject, sample: PointSample, affordance: str | None
) -> tuple[np.ndarray, list[tuple[str, object]]]:
    """RGBA colours (n, 4) and legend entries for a sample.

    With ``affordance``: the region in red, the rest grey (soft labels, if
    present, blend between them).  Without: one colour per part.
    """
    from matplotlib import colormaps
    from matplotlib.colors import to_rgba

    if affordance is not None:
        a = vocab.canonical_affordance(affordance)
        col = vocab.AFFORDANCE_INDEX[a]
        w = (
            sample.soft_labels[:, col]
            if sample.soft_labels is not None
            else sample.labels[:, col].astype(float)
        )
        fg, bg = np.array(to_rgba(REGION_COLOR)), np.array(to_rgba(BACKGROUND_COLOR))
        colors = np.clip(
            w[:, None] * fg + (1 - w[:, None]) * bg, 0.0, 1.0
        )  # float32 blend can overshoot 1
        return colors, [(a, REGION_COLOR), ("other", BACKGROUND_COLOR)]
    cmap = colormaps["tab10"] if len(obj.parts) <= 10 else colormaps["tab20"]
    colors = np.array([cmap(i % cmap.N) for i in sample.part_ids])
    legend = []
    for i, p in enumerate(obj.parts):
        affs = ", ".join(a for a in vocab.AFFORDANCES if a in p.affordances) or "none"
        legend.append((f"{p.name}: {affs}", cmap(i % cmap.N)))
    return colors, legend


def draw_object(
    obj: LabeledObject,
    out: str | Path,
    *,
    affordance: str | None = None,
    n_points: int = 4096,
    seed: int = 0,
    views: Sequence[tuple[float, float]] = DEFAULT_VIEWS,
    soft: bool = False,
) -> Path:
    """Save a PNG of ``obj``'s sampled point cloud from several viewpoints.

    Args:
        obj: the object.
        out: PNG path (written atomically).
        affordance: highlight this region; ``None`` colours by part.
        n_points: points to sample.
        seed: sampling seed.
        views: (elevation, azimuth) pairs in degrees, one panel each.
        soft: colour by soft labels (only with ``affordance``).

    Returns:
        The written path.
    """
    plt = _pyplot()
    if affordance is not None:
        a = vocab.canonical_affordance(affordance)
        if a not in obj.affordances:
            raise ValueError(
                f"{obj.category} has no {a!r} region; its affordances are: {', '.join(obj.affordances)}"
            )
    sample = obj.sample_points(n_points, np.random.default_rng(seed), soft=soft)
    colors, legend = point_colors(obj, sample, affordance)
    fig = plt.figure(figsize=(3.2 * len(views), 3.6))
    for k, (elev, azim) in enumerate(views):
        ax = fig.add_subplot(1, len(views), k + 1, projection="3d")
        ax.scatter(*sample.xyz.T, c=colors, s=1.5, depthshade=False, linewidths=0)
        ax.view_init(elev=elev, azim=azim)
        _set_equal(ax, sample.xyz)
    size = " x ".join(f"{e * 100:.1f}" for e in obj.extents)
    variant = obj.params.get("variant")
    # an imported object has no seed or variant worth naming
    name = f"{obj.category} seed {obj.seed}" + (f" ({variant})" if variant else "")
    title = f"{name}, {size} cm"
    if affordance is not None:
        title += f", region: {vocab.canonical_affordance(affordance)}"
    fig.suptitle(title, fontsize=10)
    handles = [plt.Line2D([], [], marker="o", ls="", color=c, label=label) for label, c in legend]
    fig.legend(
        handles=handles, loc="lower center", ncol=min(4, len(handles)), fontsize=8, frameon=False
    )
    fig.subplots_adjust(left=0, right=1, top=0.88, bottom=0.14, wspace=0)
    return save_figure(fig, out)


def draw_gallery(
    objects: Sequence[LabeledObject], out: str | Path, *, n_points: int = 2048, cols: int = 6
) -> Path:
    """One panel per object, coloured by part: a contact sheet of the library."""
    plt = _pyplot()
    rows = int(np.ceil(len(objects) / cols))
    fig = plt.figure(figsize=(2.6 * cols, 2.8 * rows))
    for k, obj in enumerate(objects):
        sample = obj.sample_points(n_points, np.random.default_rng(0))
        colors, _ = point_colors(obj, sample, None)
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        ax.scatter(*sample.xyz.T, c=colors, s=0.8, depthshade=False, linewidths=0)
        ax.view_init(elev=25, azim=-60)
        _set_equal(ax, sample.xyz)
        ax.set_title(f"{obj.category} ({max(obj.extents) * 100:.0f} cm)", fontsize=8)
    fig.subplots_adjust(left=0, right=1, top=0.95, bottom=0, wspace=0, hspace=0.1)
    return save_figure(fig, out)


def save_figure(fig, out: str | Path, dpi: int = 110) -> Path:
    """Write a matplotlib figure to PNG atomically and close it."""
    plt = _pyplot()
    out = Path(out)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    return out


def draw_point_values(
    points: np.ndarray,
    panels: Sequence[tuple[str, np.ndarray]],
    out: str | Path,
    *,
    title: str = "",
    view: tuple[float, float] = (25.0, -60.0),
) -> Path:
    """Save one cloud coloured by several per-point values, side by side.

    Used to compare a predicted region with the true one: each panel blends
    from grey (0) to the region colour (1).

    Args:
        points: (N, 3) float.
        panels: (panel title, (N,) values in [0, 1]) pairs.
        out: PNG path (written atomically).
        title: figure title.
        view: (elevation, azimuth) in degrees.
    """
    from matplotlib.colors import to_rgba

    plt = _pyplot()
    pts = np.asarray(points, dtype=np.float64)
    fg, bg = np.array(to_rgba(REGION_COLOR)), np.array(to_rgba(BACKGROUND_COLOR))
    fig = plt.figure(figsize=(3.4 * len(panels), 3.6))
    for k, (name, values) in enumerate(panels):
        w = np.clip(np.asarray(values, dtype=np.float64), 0.0, 1.0)
        if w.shape != (len(pts),):
            raise ValueError(f"panel {name!r} has {w.shape} values for {len(pts)} points")
        ax = fig.add_subplot(1, len(panels), k + 1, projection="3d")
        ax.scatter(
            *pts.T,
            c=np.clip(w[:, None] * fg + (1 - w[:, None]) * bg, 0, 1),
            s=2,
            depthshade=False,
            linewidths=0,
        )
        ax.view_init(elev=view[0], azim=view[1])
        _set_equal(ax, pts)
        ax.set_title(name, fontsize=9)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.subplots_adjust(left=0, right=1, top=0.85, bottom=0.02, wspace=0)
    return save_figure(fig, out)
