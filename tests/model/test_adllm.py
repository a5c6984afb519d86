"""3D-ADLLM on the tiny LLM: sequence layout, losses, <AFF> gathering, state round trip."""

from __future__ import annotations

import pytest
import torch

from affsim.model.adllm import AdllmConfig, AffordanceLLM
from affsim.model.backbones.point_bert import PointBertConfig
from affsim.model.llm import LlmConfig
from affsim.model.rops import SegmenterConfig
from tests.model.helpers import TINY_BACKBONE

N = 128


@pytest.fixture(scope="module")
def model() -> AffordanceLLM:
    torch.manual_seed(0)
    cfg = AdllmConfig(
        llm=LlmConfig(backend="tiny"),
        point_encoder=PointBertConfig(num_groups=8, group_size=16, dim=32, depth=1, heads=2),
        segmenter=SegmenterConfig(backbone_overrides=TINY_BACKBONE, decoder_dim=32),
    )
    return AffordanceLLM(cfg).eval()


def _cloud(b: int = 2) -> torch.Tensor:
    g = torch.Generator().manual_seed(1)
    return torch.rand(b, N, 3, generator=g) * 2 - 1


def test_forward_shapes_and_text_loss_on_answer_tokens_only(
    model: AffordanceLLM, monkeypatch
) -> None:
    seen = []
    logits = model.bundle.logits

    def spy(hidden):
        seen.append(hidden.shape[0])
        return logits(hidden)

    monkeypatch.setattr(model.bundle, "logits", spy)
    out = model(
        _cloud(), ["Where do I hold this mug?", "Which part of this knife cuts, please tell me?"]
    )
    assert out.mask_logits.shape == (2, N)
    assert out.aff_hidden.shape == (2, model.bundle.hidden_size)
    assert torch.isfinite(out.text_loss)
    # The vocabulary projection saw exactly the answer tokens of both samples,
    # never the prompt or the point tokens.
    assert seen == [2 * len(model._answer_ids)]


def test_aff_hidden_is_the_hidden_state_at_the_aff_position(model: AffordanceLLM) -> None:
    xyz = _cloud(1)
    q = "Where do I hold this mug?"
    out = model(xyz, [q])
    n_tok = 1 + model.cfg.point_encoder.num_groups
    ids, att, _, start = model._sequences([q], [model._answer_ids], n_tok)
    hidden = model.bundle.hidden_states(model._embed(xyz, ids, start), att)
    pos = int((ids[0] == model.bundle.aff_token_id).nonzero()[0])
    assert torch.allclose(out.aff_hidden[0], hidden[0, pos], atol=1e-5)
    # the point tokens sit right after the chat prefix
    assert start == len(model._prefix_ids) and ids.shape[1] == len(model._prefix_ids) + n_tok + len(
        model._tokenize(q)
    ) + len(model._answer_ids)


def test_batching_does_not_change_a_sample(model: AffordanceLLM) -> None:
    xyz = _cloud(2)
    qs = ["Where do I hold this mug?", "Show me the part of the knife that affords cut, please."]
    both = model(xyz, qs).mask_logits
    alone = model(xyz[1:], qs[1:]).mask_logits
    assert torch.allclose(both[1], alone[0], atol=1e-4)


def test_inference_without_the_text_loss_gives_the_same_mask(model: AffordanceLLM) -> None:
    xyz = _cloud(2)
    qs = ["Where do I hold this mug?", "Which part can pour the water out?"]
    with torch.no_grad():
        full = model(xyz, qs)
        fast = model(xyz, qs, text_loss=False)
    assert full.text_loss is not None and fast.text_loss is None
    assert torch.equal(full.mask_logits, fast.mask_logits)


def test_masks_depend_on_the_question(model: AffordanceLLM) -> None:
    xyz = _cloud(1)
    a = model(xyz, ["Where do I hold this mug?"]).mask_logits
    b = model(xyz, ["Which part can pour the water out?"]).mask_logits
    assert not torch.allclose(a, b)


def test_trainable_state_round_trip_and_strictness(model: AffordanceLLM) -> None:
    state = model.trainable_state_dict()
    assert any(k.startswith("llm.") for k in state) and "segmenter.decoder.mask_query" in state
    # nothing of the frozen base LLM is in it
    n_state = sum(v.numel() for v in state.values())
    n_train = sum(p.numel() for p in model.parameters_to_train())
    assert n_state >= n_train and n_state < sum(p.numel() for p in model.parameters())
    model.load_trainable_state_dict(state)
    with pytest.raises(KeyError, match="missing"):
        model.load_trainable_state_dict(
            {k: v for k, v in state.items() if k != "aff_proj.0.weight"}
        )
    with pytest.raises(KeyError, match="unexpected"):
        model.load_trainable_state_dict({**state, "projector.9.weight": torch.zeros(1)})


def test_answer_generates_text_and_a_mask(model: AffordanceLLM) -> None:
    logits, text, generated = model.answer(_cloud(1), "Where do I hold this mug?", max_new_tokens=6)
    assert logits.shape == (N,)
    assert isinstance(text, str) and isinstance(generated, bool)


def test_label_route_adds_the_dense_maps_weighted_by_the_affordance_head(model) -> None:
    xyz = _cloud(2)
    prompt = torch.randn(2, model.cfg.segmenter.decoder_dim)
    with torch.no_grad():
        out = model._decode(xyz, prompt, None, None, torch.zeros(2, 1))
        seg = model.segmenter.segment(xyz, prompt[:, None])
        weights = model.affordance_head(prompt).softmax(-1)
    expected = seg.mask_logits + (weights[:, None, :] * seg.dense_logits).sum(-1)
    assert torch.allclose(out.mask_logits, expected, atol=1e-5)
    assert out.affordance_logits.shape == (2, 18)


def test_a_label_route_needs_both_heads() -> None:
    with pytest.raises(ValueError, match="label_route"):
        AdllmConfig(affordance_head=False)
    AdllmConfig(affordance_head=False, label_route=False)  # the paper's model
