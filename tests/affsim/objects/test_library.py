"""Every procedural family, over 20 seeds: valid, sized, labelled, varied, reproducible."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
import trimesh

from affsim import vocab
from affsim.objects import family, make_object
from affsim.objects.fidelity import collision_fidelity

SEEDS = range(20)
N_POINTS = 2048
# A region must cover at least this share of the visible surface, and at most
# this share (a region that is the whole object tells a model nothing).
MIN_SHARE, MAX_SHARE = 0.005, 0.985
# The fast tier (`make test-fast`) sweeps one family; `make test` all 23.
FAST_CATEGORIES = ("Mug",)
# Under xdist each category is its own work unit (tests/conftest.py,
# SPLIT_BY_PARAMETER): its 20 objects are built once by the cache below.
ALL_CATEGORIES = [
    pytest.param(c, marks=() if c in FAST_CATEGORIES else pytest.mark.slow)
    for c in vocab.CATEGORIES
]


@cache
def built(category: str, seed: int):
    return make_object(category, seed)


@cache
def sampled(category: str, seed: int):
    return built(category, seed).sample_points(N_POINTS, np.random.default_rng(seed))


@pytest.mark.parametrize("category", ALL_CATEGORIES)
def test_objects_are_valid_and_real_sized(category: str) -> None:
    fam = family(category)
    lo, hi = fam.size_range
    for seed in SEEDS:
        obj = built(category, seed)
        assert obj.category == category and obj.seed == seed
        for part in obj.parts:
            v = part.mesh.vertices
            assert np.isfinite(v).all(), (seed, part.name)
            assert part.mesh.area > 1e-6, (seed, part.name)
            assert part.mesh.area_faces.min() > 0, (
                f"degenerate face in {category} {seed} {part.name}"
            )
            for piece in part.pieces:
                assert piece.is_watertight and piece.volume > 0, (seed, part.name)
        size = float(obj.extents.max())
        assert lo <= size <= hi, (
            f"{category} seed {seed}: largest extent {size:.3f} m outside {fam.size_range}"
        )
        assert obj.bounds[0, 2] == pytest.approx(0.0, abs=1e-9), "objects rest on z = 0"
        assert np.allclose(obj.bounds[:, :2].sum(axis=0), 0.0, atol=1e-9), "centred in x, y"


@pytest.mark.parametrize("category", ALL_CATEGORIES)
def test_mass_properties_are_physical(category: str) -> None:
    for seed in SEEDS[:5]:
        obj = built(category, seed)
        mp = obj.mass_properties
        assert 0.005 < mp.mass < 400.0, f"{category} {seed}: mass {mp.mass:.3f} kg"
        lo, hi = obj.bounds
        assert np.all(mp.com >= lo - 1e-6) and np.all(mp.com <= hi + 1e-6)
        eig = np.linalg.eigvalsh(mp.inertia)
        assert eig.min() > 0
        # triangle inequality of principal moments holds for any real body
        assert eig[0] + eig[1] >= eig[2] * (1 - 1e-6)


@pytest.mark.parametrize("category", ALL_CATEGORIES)
def test_every_listed_affordance_has_a_plausible_region(category: str) -> None:
    expected = vocab.category_affordances(category)
    for seed in SEEDS:
        obj = built(category, seed)
        assert set(obj.affordances) == set(expected)
        sample = sampled(category, seed)
        for a in expected:
            share = float(sample.mask(a).mean())
            assert MIN_SHARE <= share <= MAX_SHARE, (
                f"{category} seed {seed}: {a} covers {share:.1%}"
            )
        # affordances the category does not list never appear
        others = [vocab.AFFORDANCE_INDEX[a] for a in vocab.AFFORDANCES if a not in expected]
        assert not sample.labels[:, others].any()


@pytest.mark.parametrize("category", ALL_CATEGORIES)
def test_labels_agree_with_parts(category: str) -> None:
    obj = built(category, 0)
    sample = sampled(category, 0)
    assert sample.xyz.shape == (N_POINTS, 3) and sample.xyz.dtype == np.float32
    assert sample.labels.shape == (N_POINTS, 18) and sample.labels.dtype == np.bool_
    assert np.array_equal(sample.labels, obj.part_label_matrix[sample.part_ids])
    assert np.allclose(np.linalg.norm(sample.normals, axis=1), 1.0, atol=1e-4)
    # each point lies on the surface of the part it is labelled with
    for pid, part in enumerate(obj.parts):
        pts = sample.xyz[sample.part_ids == pid][:50].astype(np.float64)
        if len(pts):
            _, dist, _ = trimesh.proximity.closest_point(part.mesh, pts)
            assert dist.max() < 1e-5, (part.name, dist.max())


@pytest.mark.parametrize("category", ALL_CATEGORIES)
def test_seeds_give_meaningful_variation(category: str) -> None:
    fam = family(category)
    objs = [built(category, s) for s in SEEDS]
    # a parameter varies if its values differ among the seeds that draw it
    # (variant-specific parameters exist only for their variant)
    values: dict[str, list[float]] = {}
    for o in objs:
        for k, v in o.params.items():
            if isinstance(v, float | int) and not isinstance(v, bool):
                values.setdefault(k, []).append(float(v))
    varying = {k for k, vs in values.items() if len(vs) > 1 and np.std(vs) > 0}
    for o in objs:
        mine = varying & set(o.params)
        assert len(mine) >= 3, f"{category} seed {o.seed}: only {sorted(mine)} vary"
    variants = {o.params["variant"] for o in objs}
    for v in variants:
        assert v in fam.variants, f"{category}: variant {v!r} not declared in {fam.variants}"
    if len(fam.variants) > 1:
        assert len(variants) >= 2, f"{category}: 20 seeds gave a single variant {variants}"
    sizes = {round(float(o.extents.max()), 4) for o in objs}
    assert len(sizes) >= 10


@pytest.mark.parametrize("category", ALL_CATEGORIES)
def test_convex_pieces_follow_the_visual_mesh(category: str) -> None:
    for seed in (0, 7):
        fid = collision_fidelity(built(category, seed), n=800)
        assert fid.within_tolerance(), f"{category} seed {seed}: {fid}"


@pytest.mark.parametrize("category", ["Mug", "Chair", "Keyboard"])
def test_same_seed_same_arrays(category: str) -> None:
    a, b = make_object(category, 11), make_object(category, 11)
    assert a.params == b.params
    for pa, pb in zip(a.parts, b.parts, strict=True):
        assert np.array_equal(pa.mesh.vertices, pb.mesh.vertices)
        assert np.array_equal(pa.mesh.faces, pb.mesh.faces)
    sa = a.sample_points(512, np.random.default_rng(5), soft=True)
    sb = b.sample_points(512, np.random.default_rng(5), soft=True)
    for field in ("xyz", "normals", "labels", "part_ids", "soft_labels"):
        assert np.array_equal(getattr(sa, field), getattr(sb, field)), field
    assert make_object(category, 12).params != a.params, "another seed, another object"


def test_soft_labels_fall_off_outside_regions() -> None:
    obj = built("Mug", 0)
    s = obj.sample_points(3000, np.random.default_rng(0), soft=True)
    col = vocab.affordance_index("grasp")
    hard, soft = s.labels[:, col], s.soft_labels[:, col]
    assert np.all(soft[hard] == 1.0)
    assert np.all((soft[~hard] >= 0) & (soft[~hard] < 0.5)), (
        "binarising at 0.5 gives the hard region"
    )
    # a Gaussian of the distance to the nearest handle point, sigma = 2% of the diagonal
    d = np.linalg.norm(s.xyz[~hard][:, None] - s.xyz[hard][None], axis=2).min(axis=1)
    sigma = 0.02 * np.linalg.norm(obj.extents)
    expected = np.minimum(0.5 * np.exp(-0.5 * (d / sigma) ** 2), 0.498)
    assert np.allclose(soft[~hard], expected, atol=1e-5)


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (lambda: make_object("Spaceship", 0), ValueError, "valid category names"),
        (lambda: make_object("Mug", 1.5), TypeError, "non-negative integer"),
        (lambda: make_object("Mug", "3"), TypeError, "non-negative integer"),
        (lambda: make_object("Mug", -1), ValueError, "non-negative"),
        (lambda: make_object("Mug", True), TypeError, "non-negative integer"),
        (
            lambda: built("Mug", 0).sample_points(0, np.random.default_rng(0)),
            ValueError,
            "positive integer",
        ),
        (
            lambda: built("Mug", 0).sample_points(-5, np.random.default_rng(0)),
            ValueError,
            "positive integer",
        ),
        (lambda: built("Mug", 0).sample_points(10, 3), TypeError, "numpy.random.Generator"),
        (lambda: sampled("Mug", 0).mask("fly"), ValueError, "valid affordance names"),
        (lambda: built("Mug", 0).part("lid"), KeyError, "parts: body, rim, handle"),
    ],
)
def test_bad_input_raises_clear_errors(call, error, message) -> None:
    with pytest.raises(error, match=message):
        call()
