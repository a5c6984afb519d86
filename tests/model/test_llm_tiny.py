"""affsim.model.llm: the tiny backend end to end (tokens, trainable weights, forward, generate).

These tests use the default cache, so the SmolLM2 GGUF tokenizer is converted
once per machine (in whichever test first needs it) and then read back in well
under a second.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import torch

from affsim.model import llm
from affsim.model.llm import AFF_TOKEN, ANSWER, LlmBundle, LlmConfig, load_llm
from tests.model.llm_helpers import (
    TEXTS,
    answer_loss,
    chat_batch,
    one_thread,  # noqa: F401  (autouse: one intra-op thread)
    perturb_trainables,
)


@pytest.fixture(scope="module")
def tiny(tiny_llm: LlmBundle) -> LlmBundle:
    """The session's tiny bundle (tests/model/conftest.py); tests that change weights load their own."""
    return tiny_llm


def test_aff_token_is_one_special_token(tiny: LlmBundle) -> None:
    tok = tiny.tokenizer
    assert tiny.answer == ANSWER == "Sure, it is <AFF>."
    assert tok.convert_tokens_to_ids(AFF_TOKEN) == tiny.aff_token_id
    ids = tok(ANSWER, add_special_tokens=False)["input_ids"]
    assert ids.count(tiny.aff_token_id) == 1
    assert tok.decode([tiny.aff_token_id]).strip() == AFF_TOKEN
    assert tiny.model.get_input_embeddings().weight.shape[0] >= len(tok)
    assert tiny.hidden_size == 64 and tiny.device == torch.device("cpu")


def test_only_lora_and_aff_rows_are_trainable(tiny: LlmBundle) -> None:
    named = {n: p for n, p in tiny.model.named_parameters() if p.requires_grad}
    assert named and len(named) == len(tiny.parameters_to_train())
    token_rows = [n for n in named if "trainable_tokens_delta" in n]
    lora = [n for n in named if "lora_A" in n or "lora_B" in n]
    assert sorted(token_rows + lora) == sorted(named)
    # Tied embeddings: one (1, H) row serves both the input embedding and lm_head.
    assert len(token_rows) == 1 and named[token_rows[0]].shape == (1, tiny.hidden_size)
    # 2 layers x 4 targets x (A, B)
    assert len(lora) == 16
    total = sum(p.numel() for p in tiny.model.parameters())
    assert sum(p.numel() for p in named.values()) < 0.01 * total


def test_hidden_states_and_logits_equal_the_hf_forward() -> None:
    bundle = load_llm(LlmConfig(backend="tiny"))
    perturb_trainables(bundle)
    ids, _ = chat_batch(bundle, TEXTS[:1])
    mask = torch.ones_like(ids)
    with torch.no_grad():
        hidden = bundle.hidden_states(bundle.embed(ids), mask)
        ref = bundle.model(input_ids=ids, attention_mask=mask, output_hidden_states=True)
        assert hidden.shape == (1, ids.shape[1], bundle.hidden_size)
        torch.testing.assert_close(hidden, ref.hidden_states[-1], rtol=0, atol=1e-5)
        rows = torch.tensor([3, ids.shape[1] - 3, ids.shape[1] - 1])
        logits = bundle.logits(hidden[0, rows])
        assert logits.shape == (3, ref.logits.shape[-1])
        torch.testing.assert_close(logits, ref.logits[0, rows], rtol=0, atol=1e-4)
        # The <AFF> column comes from the trainable row, not the frozen matrix.
        aff = bundle.aff_token_id
        torch.testing.assert_close(logits[:, aff], ref.logits[0, rows, aff], rtol=0, atol=1e-4)


def test_padding_does_not_change_real_tokens() -> None:
    bundle = load_llm(LlmConfig(backend="tiny"))
    perturb_trainables(bundle)
    ids, mask = chat_batch(bundle, TEXTS)
    with torch.no_grad():
        batch = bundle.hidden_states(bundle.embed(ids), mask)
        for i in range(len(TEXTS)):
            n = int(mask[i].sum())
            alone = bundle.hidden_states(bundle.embed(ids[i : i + 1, :n]), mask[i : i + 1, :n])
            torch.testing.assert_close(batch[i, :n], alone[0], rtol=0, atol=1e-5)
            # Left padding gives the same states too (positions count real tokens).
            left = torch.roll(ids[i : i + 1], ids.shape[1] - n, dims=1)
            left_mask = torch.roll(mask[i : i + 1], ids.shape[1] - n, dims=1)
            lstates = bundle.hidden_states(bundle.embed(left), left_mask)
            torch.testing.assert_close(lstates[0, -n:], alone[0], rtol=0, atol=1e-5)


def test_embed_gradient_reaches_only_the_aff_row() -> None:
    bundle = load_llm(LlmConfig(backend="tiny"))
    ids = torch.tensor([[5, bundle.aff_token_id, 7]])
    bundle.embed(ids).sum().backward()
    grads = {n: p.grad for n, p in bundle.model.named_parameters() if p.requires_grad}
    (delta,) = [g for n, g in grads.items() if "trainable_tokens_delta" in n]
    torch.testing.assert_close(delta, torch.ones(1, bundle.hidden_size))
    assert all(g is None for n, g in grads.items() if "lora" in n)


def test_optimiser_steps_change_only_trainable_params() -> None:
    bundle = load_llm(LlmConfig(backend="tiny")).train()
    before = {k: v.clone() for k, v in bundle.model.state_dict().items()}
    trainable = set(bundle.trainable_state_dict())
    ids, mask = chat_batch(bundle, TEXTS)
    non_aff = torch.arange(0, 1000).reshape(1, -1)
    emb_before = bundle.embed(non_aff).detach()
    opt = torch.optim.AdamW(bundle.parameters_to_train(), lr=1e-2)
    losses = []
    for _ in range(3):
        opt.zero_grad()
        loss = answer_loss(bundle, ids, mask)
        loss.backward()
        opt.step()
        losses.append(loss.item())
    after = bundle.model.state_dict()
    changed = {k for k in before if not torch.equal(before[k], after[k])}
    # The state dict also lists the tied lm_head adapter's row under its own name:
    # the same tensor as the embedding's row.
    ptrs = {p.data_ptr() for p in bundle.parameters_to_train()}
    aliases = {k for k, v in after.items() if v.data_ptr() in ptrs}
    assert trainable <= aliases and len(aliases - trainable) == 1
    assert changed == aliases  # every trainable tensor moved, nothing else did
    assert losses[-1] < losses[0]
    torch.testing.assert_close(bundle.embed(non_aff).detach(), emb_before, rtol=0, atol=0)
    aff = torch.tensor([[bundle.aff_token_id]])
    (delta,) = [
        v for k, v in bundle.trainable_state_dict().items() if "trainable_tokens_delta" in k
    ]
    torch.testing.assert_close(bundle.embed(aff)[0, 0].detach(), delta[0], rtol=0, atol=0)


def test_trainable_state_dict_round_trip() -> None:
    cfg = LlmConfig(backend="tiny")
    trained = load_llm(cfg)
    perturb_trainables(trained)
    state = trained.trainable_state_dict()
    assert all(not v.requires_grad for v in state.values())
    fresh = load_llm(cfg)
    ids, mask = chat_batch(trained, TEXTS)
    with torch.no_grad():
        h_fresh = fresh.hidden_states(fresh.embed(ids), mask)
        h_trained = trained.hidden_states(trained.embed(ids), mask)
        assert not torch.allclose(h_fresh, h_trained)
        fresh.load_trainable_state_dict(state)
        h_loaded = fresh.hidden_states(fresh.embed(ids), mask)
        assert torch.equal(h_loaded, h_trained)
        assert torch.equal(fresh.logits(h_loaded[:, -2]), trained.logits(h_trained[:, -2]))


def test_load_trainable_state_dict_is_strict() -> None:
    bundle = load_llm(LlmConfig(backend="tiny"))
    good = bundle.trainable_state_dict()
    name = next(iter(good))
    missing = {k: v for k, v in good.items() if k != name}
    with pytest.raises(ValueError, match="missing keys.*" + re.escape(name)):
        bundle.load_trainable_state_dict(missing)
    with pytest.raises(ValueError, match=r"unexpected keys.*extra\.weight"):
        bundle.load_trainable_state_dict({**good, "extra.weight": torch.zeros(1)})
    wrong = {**good, name: torch.zeros(*good[name].shape, 2) + 1}
    with pytest.raises(ValueError, match="shape mismatches"):
        bundle.load_trainable_state_dict(wrong)
    # A rejected dict loads nothing.
    now = bundle.trainable_state_dict()
    assert all(torch.equal(now[k], good[k]) for k in good)


def test_same_seed_same_bundle_other_seed_other_rows() -> None:
    a = load_llm(LlmConfig(backend="tiny", seed=3)).trainable_state_dict()
    b = load_llm(LlmConfig(backend="tiny", seed=3)).trainable_state_dict()
    c = load_llm(LlmConfig(backend="tiny", seed=4)).trainable_state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_num_layers_truncates_the_decoder() -> None:
    bundle = load_llm(LlmConfig(backend="tiny", num_layers=1))
    assert len(bundle.model.get_base_model().get_decoder().layers) == 1
    assert bundle.model.config.num_hidden_layers == 1
    ids, mask = chat_batch(bundle, TEXTS[:1])
    with torch.no_grad():
        ref = bundle.model(input_ids=ids, output_hidden_states=True)
        assert len(ref.hidden_states) == 2  # embeddings + one layer
        hidden = bundle.hidden_states(bundle.embed(ids), mask)
        torch.testing.assert_close(hidden, ref.hidden_states[-1], rtol=0, atol=1e-5)
    with pytest.raises(ValueError, match="num_layers=3 exceeds the model's 2"):
        load_llm(LlmConfig(backend="tiny", num_layers=3))


def test_generate_is_greedy_and_deterministic() -> None:
    bundle = load_llm(LlmConfig(backend="tiny"))
    perturb_trainables(bundle)
    ids = bundle.tokenize(bundle.chat_prompt("hello"))[None]
    ones = torch.ones_like(ids)
    embeds = bundle.embed(ids).detach()
    first = bundle.generate(embeds, ones, max_new_tokens=6)
    bundle.train()  # dropout must not leak into decoding
    second = bundle.generate(embeds, ones, max_new_tokens=6)
    assert bundle.model.training  # the mode is restored
    bundle.eval()
    assert first == second and len(first) == 6
    assert all(isinstance(t, int) for t in first)
    # The same tokens as HF's own greedy decoding.
    with torch.no_grad():
        ref = bundle.model.generate(
            input_ids=ids, attention_mask=ones, max_new_tokens=6, do_sample=False
        )
    assert first == ref[0, ids.shape[1] :].tolist()


def test_generate_with_hidden_matches_the_full_forward() -> None:
    bundle = load_llm(LlmConfig(backend="tiny"))
    perturb_trainables(bundle)
    ids = bundle.tokenize(bundle.chat_prompt("hello"))[None]
    new, hidden = bundle.generate_with_hidden(bundle.embed(ids), None, max_new_tokens=5)
    assert new == bundle.generate(bundle.embed(ids), None, max_new_tokens=5)
    assert hidden.shape == (len(new), bundle.hidden_size)
    full = torch.cat([ids, torch.tensor([new])], dim=1)
    with torch.no_grad():
        states = bundle.hidden_states(bundle.embed(full), torch.ones_like(full))
    torch.testing.assert_close(hidden, states[0, ids.shape[1] :], rtol=0, atol=1e-5)
    with pytest.raises(ValueError, match=r"\(1, T, H\).*\(2, "):
        bundle.generate(bundle.embed(full.repeat(2, 1)), None)


def test_chat_prompt_applies_the_template(tiny: LlmBundle) -> None:
    prompt = tiny.chat_prompt("where is the handle?")
    assert prompt.startswith("<|im_start|>system\nYou are a helpful AI assistant named SmolLM")
    assert "<|im_start|>user\nwhere is the handle?<|im_end|>\n" in prompt
    assert prompt.endswith("<|im_start|>assistant\n")
    # tokenize() adds no second BOS: the template's own tokens start the ids.
    ids = tiny.tokenize(prompt)
    assert ids[0] == tiny.tokenizer.convert_tokens_to_ids("<|im_start|>")
    assert (ids == tiny.tokenizer.bos_token_id).sum() == prompt.count("<|im_start|>")


def test_without_lora_only_the_aff_row_trains() -> None:
    bundle = load_llm(LlmConfig(backend="tiny", lora=False))
    names = list(bundle.trainable_state_dict())
    assert len(names) == 1 and "trainable_tokens_delta" in names[0]
    # The tied lm_head follows the trainable embedding row.
    perturb_trainables(bundle)
    ids, mask = chat_batch(bundle, TEXTS[:1])
    with torch.no_grad():
        ref = bundle.model(input_ids=ids)
        hidden = bundle.hidden_states(bundle.embed(ids), mask)
        torch.testing.assert_close(bundle.logits(hidden[0]), ref.logits[0], rtol=0, atol=1e-4)
        delta = bundle.trainable_state_dict()[names[0]]
        torch.testing.assert_close(
            bundle.logits(hidden[0])[:, bundle.aff_token_id],
            hidden[0] @ delta[0],
            rtol=0,
            atol=1e-4,
        )
    frozen = load_llm(LlmConfig(backend="tiny", lora=False, train_aff_token=False))
    assert frozen.parameters_to_train() == [] and frozen.trainable_state_dict() == {}
    ids, mask = chat_batch(frozen, TEXTS[:1])
    with torch.no_grad():
        ref = frozen.model(input_ids=ids, output_hidden_states=True)
        torch.testing.assert_close(
            frozen.hidden_states(frozen.embed(ids), mask), ref.hidden_states[-1], rtol=0, atol=1e-5
        )


@pytest.mark.real_llm
def test_untied_model_folder_trains_both_aff_rows(tiny: LlmBundle, tmp_path: Path) -> None:
    from transformers import LlamaConfig, LlamaForCausalLM

    # A local HF folder with separate lm_head weights (Phi-3 style), via the path backend.
    tok_dir = llm.ensure_smollm2_tokenizer()
    from transformers import AutoTokenizer

    tok = AutoTokenizer.from_pretrained(tok_dir)
    config = LlamaConfig(
        vocab_size=len(tok),
        hidden_size=32,
        num_hidden_layers=1,
        num_attention_heads=2,
        num_key_value_heads=1,
        intermediate_size=64,
        tie_word_embeddings=False,
        pad_token_id=tok.pad_token_id,
    )
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        LlamaForCausalLM(config).save_pretrained(tmp_path)
    tok.save_pretrained(tmp_path)

    bundle = load_llm(LlmConfig(backend=str(tmp_path)))
    deltas = [n for n in bundle.trainable_state_dict() if "trainable_tokens_delta" in n]
    assert len(deltas) == 2 and any("embed_tokens" in n for n in deltas)
    assert any("lm_head" in n for n in deltas)
    perturb_trainables(bundle)
    ids, mask = chat_batch(bundle, TEXTS[:1])
    with torch.no_grad():
        ref = bundle.model(input_ids=ids, output_hidden_states=True)
        hidden = bundle.hidden_states(bundle.embed(ids), mask)
        torch.testing.assert_close(hidden, ref.hidden_states[-1], rtol=0, atol=1e-5)
        torch.testing.assert_close(bundle.logits(hidden[0]), ref.logits[0], rtol=0, atol=1e-4)
    answer_loss(bundle, ids, mask).backward()
    grads = {n: p.grad for n, p in bundle.model.named_parameters() if n in deltas}
    assert all(g is not None and g.abs().sum() > 0 for g in grads.values())
