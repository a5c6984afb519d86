"""Training-time augmentation of point clouds: the frame and the sampling must
not decide the mask.

Real clouds arrive in other frames and densities than the procedural
library's (3D AffordanceNet: centred, unit sphere, y up, 2048 area-uniform
points; affsim sensors: metres, z up, voxel-resampled partial views).  The
model normalises position and size itself (:func:`affsim.model.data.normalize_points`),
so what is left to vary is:

* **rotation** about the up axis (any heading), and with probability
  ``free_rotation`` a uniformly random rotation in 3D (a knife standing on its
  tip, as ShapeNet stores knives, instead of lying on the table);
* **anisotropic scale** per axis (a squatter mug, a longer knife), applied
  after the rotation;
* **jitter**, Gaussian, relative to the cloud's bounding-box diagonal;
* **density**: the training subset is drawn with a density gradient along a
  random direction (:func:`density_weights`) instead of uniformly.

Labels never change: every transform maps each point to one point.  All
randomness comes from the generator passed in, so a seeded run is repeatable.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class AugmentConfig:
    """How training clouds are perturbed; the defaults are the training recipe's."""

    up_rotation: bool = True  # a uniform heading about +z
    free_rotation: float = 0.25  # probability of a uniform 3D rotation instead
    scale: tuple[float, float] = (0.8, 1.25)  # per-axis scale range
    jitter: float = 0.004  # Gaussian sigma, as a fraction of the bbox diagonal
    density: float = 1.5  # strength of the density gradient (0: uniform subsets)

    def __post_init__(self) -> None:
        if not 0.0 <= self.free_rotation <= 1.0:
            raise ValueError(f"free_rotation must be a probability, got {self.free_rotation!r}")
        lo, hi = self.scale
        if not 0.0 < lo <= hi:
            raise ValueError(f"scale must be (lo, hi) with 0 < lo <= hi, got {self.scale!r}")
        if self.jitter < 0 or self.density < 0:
            raise ValueError(
                f"jitter and density must be >= 0, got {self.jitter!r}, {self.density!r}"
            )
        object.__setattr__(self, "scale", (float(lo), float(hi)))


NO_AUGMENT = AugmentConfig(
    up_rotation=False, free_rotation=0.0, scale=(1.0, 1.0), jitter=0.0, density=0.0
)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly distributed rotation matrix (3, 3) (normalised Gaussian quaternion)."""
    w, x, y, z = (q := rng.standard_normal(4)) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def heading_rotation(angle: float) -> np.ndarray:
    """Rotation (3, 3) by ``angle`` radians about +z."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def augment_points(points: np.ndarray, cfg: AugmentConfig, rng: np.random.Generator) -> np.ndarray:
    """One random perturbation of a cloud.

    Args:
        points: (N, 3) float, z up.
        cfg: what to perturb.
        rng: the only source of randomness.

    Returns:
        (N, 3) float32, point i the image of input point i.
    """
    p = np.asarray(points, dtype=np.float64)
    centre = (p.max(0) + p.min(0)) / 2
    p = p - centre
    if cfg.free_rotation > 0 and rng.random() < cfg.free_rotation:
        p = p @ random_rotation(rng).T
    elif cfg.up_rotation:
        p = p @ heading_rotation(rng.uniform(0.0, 2 * np.pi)).T
    lo, hi = cfg.scale
    if hi > lo:
        p = p * rng.uniform(lo, hi, size=3)
    if cfg.jitter > 0:
        diag = float(np.linalg.norm(p.max(0) - p.min(0)))
        p = p + rng.normal(0.0, cfg.jitter * diag, size=p.shape)
    return (p + centre).astype(np.float32)


def density_weights(points: np.ndarray, strength: float, rng: np.random.Generator) -> np.ndarray:
    """Sampling probabilities (N,) with a density gradient along a random direction.

    ``w_i ~ exp(strength * u . (p_i - c) / r)`` for a random unit vector u, the
    bbox centre c and the radius r: at strength 1.5 one end of the cloud is
    sampled about 20 times as densely as the other.
    """
    p = np.asarray(points, dtype=np.float64)
    if strength <= 0:
        return np.full(len(p), 1.0 / len(p))
    u = rng.standard_normal(3)
    u /= np.linalg.norm(u)
    c = (p.max(0) + p.min(0)) / 2
    r = max(float(np.linalg.norm(p - c, axis=1).max()), 1e-9)
    logits = strength * ((p - c) @ u) / r
    w = np.exp(logits - logits.max())
    return w / w.sum()


def augment_items(items: list, cfg: AugmentConfig, rng: np.random.Generator) -> list:
    """Each item (IRAS or ROPS) with its points perturbed by :func:`augment_points`."""
    return [replace(it, points=augment_points(it.points, cfg, rng)) for it in items]
