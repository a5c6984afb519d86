"""The Affordance Decoder: shapes, prompt dependence, permutation equivariance."""

from __future__ import annotations

import pytest
import torch

from affsim.model.decoder import AffordanceDecoder, AffordanceDecoderConfig


@pytest.fixture(scope="module")
def decoder() -> AffordanceDecoder:
    torch.manual_seed(0)
    return AffordanceDecoder(
        AffordanceDecoderConfig(point_dim=16, dim=32, heads=4, mlp_dim=64)
    ).eval()


def test_shapes_and_prompt_dependence(decoder: AffordanceDecoder) -> None:
    feats, xyz = torch.randn(2, 50, 16), torch.rand(2, 50, 3)
    a = decoder(feats, xyz, torch.randn(2, 1, 32))
    b = decoder(feats, xyz, torch.randn(2, 1, 32))
    assert a.shape == (2, 50)
    assert not torch.allclose(a, b), "the mask must depend on the prompt"


def test_points_are_permutation_equivariant(decoder: AffordanceDecoder) -> None:
    feats, xyz, prompt = torch.randn(1, 40, 16), torch.rand(1, 40, 3), torch.randn(1, 1, 32)
    perm = torch.randperm(40)
    out = decoder(feats, xyz, prompt)
    out_p = decoder(feats[:, perm], xyz[:, perm], prompt)
    assert torch.allclose(out[:, perm], out_p, atol=1e-5)


def test_gradients_reach_every_parameter(decoder: AffordanceDecoder) -> None:
    decoder.train()
    decoder.zero_grad()
    decoder(torch.randn(2, 30, 16), torch.rand(2, 30, 3), torch.randn(2, 1, 32)).sum().backward()
    dead = [
        n for n, p in decoder.named_parameters() if p.grad is None or not p.grad.abs().sum() > 0
    ]
    decoder.eval()
    assert not dead, f"parameters without gradient: {dead}"


def test_bad_config_and_prompt() -> None:
    with pytest.raises(ValueError, match="divisible"):
        AffordanceDecoderConfig(dim=30, heads=4)
    with pytest.raises(ValueError, match="depth"):
        AffordanceDecoderConfig(depth=0)
    dec = AffordanceDecoder(AffordanceDecoderConfig(point_dim=8, dim=16, heads=2))
    with pytest.raises(ValueError, match="prompt must be"):
        dec(torch.randn(1, 5, 8), torch.rand(1, 5, 3), torch.randn(1, 16))


def test_prior_sets_the_starting_share() -> None:
    dec = AffordanceDecoder(AffordanceDecoderConfig(point_dim=8, dim=16, heads=2))
    dec.set_prior(0.2)
    assert torch.isclose(dec.logit_bias.sigmoid(), torch.tensor(0.2))
    feats, xyz, prompt = torch.randn(1, 50, 8), torch.rand(1, 50, 3), torch.randn(1, 1, 16)
    with torch.no_grad():
        biased = dec(feats, xyz, prompt)
        dec.logit_bias.zero_()
        plain_logits = dec(feats, xyz, prompt)
    # the bias is added to every point's logit
    assert torch.allclose(biased - plain_logits, torch.full_like(biased, -1.3862944), atol=1e-5)
    with pytest.raises(ValueError, match="share"):
        dec.set_prior(1.0)
    plain = AffordanceDecoder(
        AffordanceDecoderConfig(point_dim=8, dim=16, heads=2, logit_bias=False)
    )
    assert "logit_bias" not in plain.state_dict()
    with pytest.raises(ValueError, match="no logit bias"):
        plain.set_prior(0.3)
