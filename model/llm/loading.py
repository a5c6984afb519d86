"""Loading a causal LM for 3D-ADLLM: the tokenizer and weights of a backend,
truncation to the first K decoder layers, the ``<AFF>`` token and peft's LoRA
and trainable-token adapters (:func:`load_llm`)."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import torch
from torch import nn

from affsim.instructions import AFF_TOKEN
from affsim.model.llm.bundle import LlmBundle
from affsim.model.llm.cache import ensure_smollm2_model, ensure_smollm2_tokenizer
from affsim.model.llm.config import PAD_TOKEN, LlmConfig

# The tiny test model.  Its vocabulary is the SmolLM2 tokenizer's.
_TINY = {
    "hidden_size": 64,
    "num_hidden_layers": 2,
    "num_attention_heads": 4,
    "num_key_value_heads": 2,
    "intermediate_size": 128,
    "max_position_embeddings": 2048,
}


def _torch_dtype(name: str) -> torch.dtype:
    return {"float32": torch.float32, "bfloat16": torch.bfloat16, "float16": torch.float16}[name]


def _tiny_model(tokenizer: Any, cfg: LlmConfig) -> nn.Module:
    from transformers import LlamaConfig, LlamaForCausalLM

    config = LlamaConfig(
        vocab_size=len(tokenizer),
        bos_token_id=tokenizer.bos_token_id,
        eos_token_id=tokenizer.eos_token_id,
        pad_token_id=tokenizer.pad_token_id,
        tie_word_embeddings=True,  # as SmolLM2, so the tied <AFF> row path is what tests exercise
        **_TINY,
    )
    # HF initialises from the global RNG: scope a seeded copy of it.
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(cfg.seed)
        model = LlamaForCausalLM(config)
    return model.to(_torch_dtype(cfg.dtype))


def _truncate_layers(model: nn.Module, num_layers: int) -> None:
    decoder = model.get_decoder()
    layers = getattr(decoder, "layers", None)
    if not isinstance(layers, nn.ModuleList):
        raise ValueError(
            f"num_layers={num_layers} needs a decoder with a `.layers` ModuleList; {type(decoder).__name__} has none"
        )
    if num_layers > len(layers):
        raise ValueError(
            f"num_layers={num_layers} exceeds the model's {len(layers)} decoder layers"
        )
    decoder.layers = nn.ModuleList(list(layers)[:num_layers])
    model.config.num_hidden_layers = num_layers
    # Some configs (Qwen2, ...) list one attention type per layer; the cache reads it.
    layer_types = getattr(model.config, "layer_types", None)
    if isinstance(layer_types, list | tuple):
        model.config.layer_types = list(layer_types)[:num_layers]


def _add_tokens(tokenizer: Any, model: nn.Module, cfg: LlmConfig) -> int:
    """Adds <AFF> (and a pad token if missing), resizes and initialises the new rows.

    Returns:
        The id of ``<AFF>``.
    """
    from transformers import AddedToken

    n_before = len(tokenizer)
    tokenizer.add_tokens(
        [AddedToken(AFF_TOKEN, special=True, normalized=False, lstrip=True)], special_tokens=True
    )
    if tokenizer.pad_token is None:
        tokenizer.add_special_tokens({"pad_token": PAD_TOKEN})
    aff_id = tokenizer.convert_tokens_to_ids(AFF_TOKEN)
    # Only rows of tokens added now: a folder that already has a trained <AFF> keeps it.
    new_ids = list(range(n_before, len(tokenizer)))
    rows = model.get_input_embeddings().weight.shape[0]
    # Models may carry more rows than tokens (Qwen2, Phi-3 pad to a multiple): never shrink.
    if len(tokenizer) > rows:
        model.resize_token_embeddings(len(tokenizer), mean_resizing=False)
    gen = torch.Generator().manual_seed(cfg.seed)
    matrices = [model.get_input_embeddings().weight]
    out = model.get_output_embeddings()
    if out is not None and out.weight is not matrices[0]:
        matrices.append(out.weight)
    with torch.no_grad():
        for w in matrices if new_ids else []:
            # Mean of the pre-existing token rows keeps the new tokens' logits and
            # inputs in distribution (Hewitt 2021); the small seeded noise keeps
            # two new tokens (<AFF>, <pad>) from being exact duplicates.
            old = w[: min(n_before, w.shape[0])].float()
            mean, std = old.mean(0), old.std(0)
            noise = torch.randn((len(new_ids), w.shape[1]), generator=gen).to(w.device)
            w[new_ids] = (mean + 0.01 * std * noise).to(w.dtype)
    model.config.vocab_size = model.get_input_embeddings().weight.shape[0]
    if model.config.pad_token_id is None:
        model.config.pad_token_id = tokenizer.pad_token_id
    return int(aff_id)


def _module_name(model: nn.Module, module: nn.Module) -> str:
    return next(n for n, m in model.named_modules() if m is module)


def _wrap_peft(model: nn.Module, cfg: LlmConfig, aff_id: int) -> nn.Module:
    from peft import LoraConfig, TrainableTokensConfig, get_peft_model

    emb = model.get_input_embeddings()
    out = model.get_output_embeddings()
    tied = out is None or out.weight is emb.weight
    token_targets = [_module_name(model, emb)]
    if not tied:
        token_targets.append(_module_name(model, out))
    if cfg.lora:
        if not cfg.train_aff_token:
            tokens = None
        elif tied:
            # A list targets the input embedding; peft ties lm_head's row to it.
            tokens = [aff_id]
        else:
            tokens = {name: [aff_id] for name in token_targets}
        peft_cfg = LoraConfig(
            r=cfg.lora_rank,
            lora_alpha=cfg.lora_alpha,
            lora_dropout=cfg.lora_dropout,
            target_modules=list(cfg.lora_targets),
            trainable_token_indices=tokens,
            bias="none",
            task_type="CAUSAL_LM",
        )
    else:
        peft_cfg = TrainableTokensConfig(token_indices=[aff_id], target_modules=token_targets)
    # LoRA's A matrices are drawn from the global RNG: scope a seeded copy of it.
    with torch.random.fork_rng(devices=[]), warnings.catch_warnings():
        # peft warns that it cannot tie adapters of tied layers in general; for
        # trainable tokens it does tie them (lm_head shares the embedding's row,
        # tested), and the warning concerns merging, which we never do.
        warnings.filterwarnings("ignore", message=".*no implementation exists to tie the adapters")
        torch.manual_seed(cfg.seed)
        return get_peft_model(model, peft_cfg)


def load_llm(cfg: LlmConfig, *, device: str | torch.device = "cpu") -> LlmBundle:
    """Loads the tokenizer and the causal LM, adds ``<AFF>``, freezes, wraps with LoRA.

    Args:
        cfg: which model and adaptation.
        device: where the model goes.

    Returns:
        The bundle, in eval mode (call ``.train()`` to train).

    Raises:
        ModuleNotFoundError: a needed offline wheel is missing (the message names the fix).
        ValueError: ``num_layers`` exceeds the model, or LoRA targets match no module.
    """
    from transformers import AutoModelForCausalLM, AutoTokenizer

    dtype = _torch_dtype(cfg.dtype)
    if cfg.backend == "tiny":
        tokenizer = AutoTokenizer.from_pretrained(ensure_smollm2_tokenizer())
        model = _tiny_model(tokenizer, cfg)
    else:
        folder = (
            ensure_smollm2_model() if cfg.backend == "smollm2" else Path(cfg.backend).expanduser()
        )
        tokenizer = AutoTokenizer.from_pretrained(folder, local_files_only=True)
        model = AutoModelForCausalLM.from_pretrained(folder, dtype=dtype, local_files_only=True)
    if cfg.num_layers is not None:
        _truncate_layers(model, cfg.num_layers)
    aff_id = _add_tokens(tokenizer, model, cfg)
    model.requires_grad_(False)
    if cfg.lora or cfg.train_aff_token:
        model = _wrap_peft(model, cfg, aff_id)
    model.to(device)
    model.eval()
    return LlmBundle(model=model, tokenizer=tokenizer, config=cfg, aff_token_id=aff_id)
