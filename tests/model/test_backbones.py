"""Point backbones: shapes, permutation behaviour, gradients, batch independence, overfit."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
import torch

from affsim.model.backbones import (
    BACKBONES,
    DgcnnConfig,
    PointBertConfig,
    PointBertEncoder,
    PointNet2,
    PointNet2Config,
    PointTransformerConfig,
    build_backbone,
)


@pytest.fixture(autouse=True)
def _one_thread() -> Iterator[None]:
    """Run on one intra-op thread: these tensors are tiny, and on a busy machine
    every parallel region waits for a descheduled thread (measured 40x slower)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _cloud(b: int, n: int, seed: int = 0) -> torch.Tensor:
    """(B, N, 3) points on the unit sphere's inside, like the callers' normalised clouds."""
    x = np.random.default_rng(seed).normal(size=(b, n, 3))
    x /= np.abs(x).max(axis=(1, 2), keepdims=True)
    return torch.from_numpy(x.astype(np.float32))


def _perm_fixing_zero(n: int, seed: int = 0) -> torch.Tensor:
    """A permutation of range(n) that keeps index 0 in place (FPS starts there)."""
    rest = np.random.default_rng(seed).permutation(np.arange(1, n))
    return torch.from_numpy(np.r_[0, rest])


def _assert_all_grads(model: torch.nn.Module) -> None:
    missing = [n for n, p in model.named_parameters() if p.grad is None or not p.grad.any()]
    assert not missing, f"no gradient reached: {missing}"


# --- Point-BERT ------------------------------------------------------------------

SMALL_BERT = PointBertConfig(num_groups=16, group_size=8, dim=32, depth=2, heads=2)


def test_point_bert_shapes_and_centres() -> None:
    torch.manual_seed(0)
    enc = PointBertEncoder(SMALL_BERT)
    xyz = _cloud(2, 128)
    tokens, centres = enc.encode(xyz)
    assert enc.out_dim == 32
    assert tokens.shape == (2, 17, 32) and centres.shape == (2, 16, 3)
    assert torch.equal(enc(xyz), tokens)
    # Centres are input points, the first one point 0 (FPS start).
    assert torch.equal(centres[:, 0], xyz[:, 0])
    assert ((centres[:, :, None] - xyz[:, None]).norm(dim=-1).amin(-1) == 0).all()


def test_point_bert_default_config_shapes() -> None:
    torch.manual_seed(0)
    enc = PointBertEncoder()
    assert enc(_cloud(1, 256)).shape == (1, 65, 256)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"num_groups": 0}, "num_groups.*0"),
        ({"dim": 30, "heads": 4}, r"dim \(30\).*heads \(4\)"),
        ({"depth": -1}, "depth.*-1"),
        ({"mlp_ratio": 0.0}, "mlp_ratio.*0.0"),
        ({"dropout": 1.0}, "dropout.*1.0"),
    ],
)
def test_point_bert_config_validation(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        PointBertConfig(**kwargs)


def test_point_bert_rejects_too_few_points() -> None:
    with pytest.raises(ValueError, match="N=10"):
        PointBertEncoder(SMALL_BERT)(_cloud(1, 10))


def test_point_bert_tokens_invariant_to_permutations_fixing_point_zero() -> None:
    torch.manual_seed(0)
    enc = PointBertEncoder(SMALL_BERT).eval()
    xyz = _cloud(2, 128)
    perm = _perm_fixing_zero(128)
    with torch.no_grad():
        a, b = enc(xyz), enc(xyz[:, perm])
    # Same FPS centres in the same order, same patches as sets, max-pooled: the
    # CLS token and every patch token are unchanged.
    torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5)


def test_point_bert_gradients_reach_every_parameter() -> None:
    torch.manual_seed(0)
    enc = PointBertEncoder(SMALL_BERT).train()
    tokens = enc(_cloud(2, 128))
    # A random projection: a plain sum would be blind to LayerNorm's output shift.
    (tokens * torch.randn_like(tokens)).sum().backward()
    _assert_all_grads(enc)


def test_point_bert_batch_independence() -> None:
    torch.manual_seed(0)
    enc = PointBertEncoder(SMALL_BERT).eval()
    xyz = _cloud(3, 128)
    with torch.no_grad():
        together = enc(xyz)
        alone = enc(xyz[1:2])
    torch.testing.assert_close(together[1:2], alone, rtol=1e-4, atol=1e-5)


# --- dense backbones ----------------------------------------------------------------

# Small versions of each network: the same code paths at test-sized cost.
SMALL = {
    # Attention at full resolution too, so every code path runs.
    "point_transformer": {
        "dims": (16, 32, 64),
        "strides": (1, 4, 4),
        "k": 8,
        "full_res_attention": True,
        "out_dim": 16,
    },
    "pointnet2": {
        "npoints": (64, 16),
        "radii": (0.4, 0.8),
        "nsamples": (16, 8),
        "sa_mlps": ((16, 16), (32, 32), (64,)),
        "fp_mlps": ((32,), (32,), (16, 16)),
        "out_dim": 16,
    },
    "dgcnn": {
        "k": 8,
        "edge_mlps": ((16, 16), (16,)),
        "emb_dim": 32,
        "head_dims": (32,),
        "out_dim": 16,
    },
}
DENSE = sorted(SMALL)


def _small(name: str, **extra: object) -> torch.nn.Module:
    torch.manual_seed(0)
    return build_backbone(name, **{**SMALL[name], **extra})


def test_registry_lists_the_dense_backbones() -> None:
    assert set(BACKBONES) == {"point_transformer", "pointnet2", "dgcnn"}
    with pytest.raises(ValueError, match=r"'pointnet3'.*dgcnn.*point_transformer.*pointnet2"):
        build_backbone("pointnet3")
    with pytest.raises(ValueError, match=r"\['width'\].*out_dim"):
        build_backbone("dgcnn", width=3)


def test_build_backbone_accepts_json_lists() -> None:
    net = build_backbone(
        "pointnet2", **{**SMALL["pointnet2"], "sa_mlps": [[16, 16], [32, 32], [64]]}
    )
    assert net.cfg.sa_mlps == ((16, 16), (32, 32), (64,))
    assert isinstance(net, PointNet2)


def test_point_transformer_stage_zero_blocks() -> None:
    assert PointTransformerConfig().stage_blocks == (0, 1, 1, 1)
    cfg = PointTransformerConfig(blocks=2, decoder_blocks=(1, 0, 1, 1), full_res_attention=True)
    assert cfg.stage_blocks == (2, 2, 2, 2) and cfg.stage_decoder_blocks == (1, 0, 1, 1)
    net = build_backbone(
        "point_transformer", **{**SMALL["point_transformer"], "full_res_attention": False}
    )
    assert [len(b) for b in net.enc] == [0, 1, 1] and [len(b) for b in net.dec] == [0, 1, 1]
    with torch.no_grad():
        assert net.eval()(_cloud(1, 128)).shape == (1, 128, 16)


@pytest.mark.parametrize("name", DENSE)
def test_default_configs_output_shapes(name: str) -> None:
    torch.manual_seed(0)
    net = build_backbone(name).eval()
    with torch.no_grad():
        out = net(_cloud(2, 512))
    assert out.shape == (2, 512, net.out_dim)
    assert torch.isfinite(out).all()


@pytest.mark.parametrize("name", DENSE)
def test_extra_input_features(name: str) -> None:
    net = _small(name, in_channels=2).eval()
    xyz = _cloud(2, 128)
    feats = torch.rand(2, 128, 2)
    with torch.no_grad():
        out = net(xyz, feats)
        assert not torch.allclose(out, net(xyz, feats + 1.0))
    assert out.shape == (2, 128, 16)
    with pytest.raises(ValueError, match=r"\(B, N, 2\), got None"):
        net(xyz)
    with pytest.raises(ValueError, match="in_channels is 0"):
        _small(name)(xyz, feats)


@pytest.mark.parametrize("name", DENSE)
def test_permutation_equivariance(name: str) -> None:
    net = _small(name).eval()
    xyz = _cloud(2, 256, seed=3)
    # FPS starts at point 0, so sampling backbones see the same centres only if
    # point 0 stays first; DGCNN samples nothing and takes any permutation.
    perm = (
        torch.from_numpy(np.random.default_rng(4).permutation(256))
        if name == "dgcnn"
        else _perm_fixing_zero(256, seed=4)
    )
    with torch.no_grad():
        out, out_perm = net(xyz), net(xyz[:, perm])
    torch.testing.assert_close(out_perm, out[:, perm], rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("name", DENSE)
def test_gradients_reach_every_parameter(name: str) -> None:
    net = _small(name).train()
    out = net(_cloud(2, 128))
    (out * torch.randn_like(out)).sum().backward()
    _assert_all_grads(net)


@pytest.mark.parametrize("name", DENSE)
def test_batch_independence(name: str) -> None:
    net = _small(name).eval()
    xyz = _cloud(3, 128, seed=5)
    with torch.no_grad():
        together, alone = net(xyz), net(xyz[1:2])
    torch.testing.assert_close(together[1:2], alone, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("name", DENSE)
def test_float64_follows_input_dtype(name: str) -> None:
    net = _small(name).double().eval()
    with torch.no_grad():
        out = net(_cloud(1, 128).double())
    assert out.dtype == torch.float64


@pytest.mark.parametrize("name", DENSE)
def test_overfits_two_halves_of_one_shape(name: str) -> None:
    # One fixed ellipsoid shell split by an oblique plane through its centre.
    rng = np.random.default_rng(6)
    d = rng.normal(size=(256, 3))
    xyz = d / np.linalg.norm(d, axis=1, keepdims=True) * [1.0, 0.6, 0.4]
    labels = torch.from_numpy(xyz @ np.array([1.0, 1.0, 0.5]) > 0).long()[None]
    xyz_t = torch.from_numpy(xyz.astype(np.float32))[None]
    net = _small(name)
    head = torch.nn.Linear(net.out_dim, 2)
    opt = torch.optim.Adam([*net.parameters(), *head.parameters()], lr=1e-2)
    net.train()
    for _ in range(40):
        loss = torch.nn.functional.cross_entropy(head(net(xyz_t)).flatten(0, 1), labels.flatten())
        opt.zero_grad()
        loss.backward()
        opt.step()
    # Scored in training mode: BatchNorm's running statistics lag 40 fast steps,
    # and what is tested here is that the features can learn the split.
    with torch.no_grad():
        acc = (head(net(xyz_t)).argmax(-1) == labels).float().mean().item()
    assert acc > 0.95, f"{name}: accuracy {acc:.3f} after 40 steps (loss {loss.item():.3f})"


@pytest.mark.parametrize(
    ("cls", "kwargs", "match"),
    [
        (PointTransformerConfig, {"strides": (2, 4, 4, 4)}, r"starting with 1.*\(2, 4, 4, 4\)"),
        (PointTransformerConfig, {"dims": (32, 60), "strides": (1, 4)}, r"share_planes \(8\).*60"),
        (
            PointTransformerConfig,
            {"blocks": (0, 1)},
            r"blocks needs one count per stage \(4 dims\).*\(0, 1\)",
        ),
        (
            PointTransformerConfig,
            {"decoder_blocks": (1, 1, 1, 1)},
            r"decoder_blocks\[0\] is 1.*full_res",
        ),
        (PointTransformerConfig, {"blocks": -1}, "blocks must.*-1"),
        (PointTransformerConfig, {"k": 0}, "k must.*0"),
        (PointNet2Config, {"radii": (0.2, -1.0)}, r"radii.*-1.0"),
        (PointNet2Config, {"npoints": (512,)}, "same length"),
        (PointNet2Config, {"fp_mlps": ((256,), ())}, "need 3 sa_mlps and fp_mlps.*3 and 2"),
        (DgcnnConfig, {"k": -3}, "k must.*-3"),
        (DgcnnConfig, {"edge_mlps": ((64, 0),)}, r"edge_mlps.*\(64, 0\)"),
        (DgcnnConfig, {"out_dim": 0}, "out_dim.*0"),
    ],
)
def test_dense_config_validation(cls: type, kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        cls(**kwargs)
