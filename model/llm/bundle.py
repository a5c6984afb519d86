"""The loaded LLM as 3D-ADLLM uses it (:class:`LlmBundle`): embeddings, hidden
states and logits as separate pieces, greedy generation that also returns the
hidden state of every generated token, and the trainable state (LoRA and the
``<AFF>`` rows) on its own."""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import Any

import torch
from torch import nn

from affsim.instructions import ANSWER
from affsim.model.llm.config import LlmConfig
from affsim.model.state import check_state


def _cache_kwarg(decoder: nn.Module) -> str:
    # transformers 5.x renames the decoder's past_key_values argument to cache.
    params = inspect.signature(decoder.forward).parameters
    return "cache" if "cache" in params else "past_key_values"


def _new_cache(config: Any) -> Any:
    from transformers import DynamicCache

    try:
        return DynamicCache(config=config)
    except TypeError:  # transformers < 4.56 takes no config
        return DynamicCache()


def _token_rows(module: nn.Module) -> tuple[nn.Module, torch.Tensor, torch.Tensor] | None:
    """(base layer, token indices (K,), trainable rows (K, H)) of a peft token adapter.

    None when ``module`` carries no active, unmerged trainable-token adapter, in
    which case its own forward is the right one.
    """
    from peft.tuners.trainable_tokens.layer import TrainableTokensLayer

    layer = getattr(module, "token_adapter", module)
    if not isinstance(layer, TrainableTokensLayer) or layer.merged or layer.disable_adapters:
        return None
    active = [a for a in layer.active_adapters if a in layer.trainable_tokens_delta]
    if len(active) != 1:
        return None
    base = layer.get_base_layer()
    if not isinstance(base, nn.Embedding | nn.Linear):
        return None
    index = torch.tensor(
        layer.token_indices[active[0]], dtype=torch.long, device=base.weight.device
    )
    return base, index, layer.trainable_tokens_delta[active[0]]


class LlmBundle:
    """A causal LM plus tokenizer, with the entry points the affordance model needs.

    Attributes:
        model: the causal LM, a ``peft.PeftModel`` when anything is trainable.
        tokenizer: its tokenizer, with ``<AFF>`` added.
        config: the :class:`LlmConfig` it was loaded from.
        aff_token_id: the id of ``<AFF>``.
        hidden_size: H, the width of embeddings and hidden states.
        answer: the trained answer, ``"Sure, it is <AFF>."``.
    """

    answer: str = ANSWER

    def __init__(self, *, model: nn.Module, tokenizer: Any, config: LlmConfig, aff_token_id: int):
        self.model = model
        self.tokenizer = tokenizer
        self.config = config
        self.aff_token_id = int(aff_token_id)
        # The plain HF model inside any peft wrapper: its submodules carry the adapters.
        self._hf = model.get_base_model() if hasattr(model, "get_base_model") else model
        self.hidden_size = int(self._hf.config.hidden_size)

    # -- modes and placement

    @property
    def device(self) -> torch.device:
        """The device of the model's weights."""
        return self._hf.get_input_embeddings().weight.device

    def train(self, mode: bool = True) -> LlmBundle:
        """Sets train mode (LoRA dropout on); the frozen weights stay frozen."""
        self.model.train(mode)
        return self

    def eval(self) -> LlmBundle:
        """Sets eval mode (deterministic forward)."""
        return self.train(False)

    def to(self, device: str | torch.device) -> LlmBundle:
        """Moves the model to ``device``."""
        self.model.to(device)
        return self

    # -- text

    def chat_prompt(self, user_text: str, system: str | None = None) -> str:
        """The chat template applied to one user turn, with the generation prompt.

        Args:
            user_text: the user's turn.
            system: a system message; ``None`` keeps the template's default
                (for SmolLM2 a 20-token "You are a helpful AI assistant named
                SmolLM, ..."), which costs every training step those tokens.

        A tokenizer without a chat template falls back to ``"User: ...\\nAssistant:"``
        (with the system text on a line before it, if given).
        """
        messages = [{"role": "user", "content": user_text}]
        if system is not None:
            messages.insert(0, {"role": "system", "content": system})
        if getattr(self.tokenizer, "chat_template", None):
            return self.tokenizer.apply_chat_template(
                messages, tokenize=False, add_generation_prompt=True
            )
        head = f"{system}\n" if system else ""
        return f"{head}User: {user_text}\nAssistant:"

    def tokenize(self, text: str) -> torch.Tensor:
        """Token ids of ``text`` as a (T,) long tensor on the model's device.

        No special tokens are added: a chat prompt already carries its own.
        """
        ids = self.tokenizer(text, add_special_tokens=False)["input_ids"]
        return torch.tensor(ids, dtype=torch.long, device=self.device)

    # -- forward pieces

    def embed(self, input_ids: torch.Tensor) -> torch.Tensor:
        """Input embeddings of token ids.

        Args:
            input_ids: (B, T) long.

        Returns:
            (B, T, H); gradients reach the trainable ``<AFF>`` row.
        """
        module = self._hf.get_input_embeddings()
        rows = _token_rows(module)
        if rows is None:
            return module(input_ids)
        base, index, delta = rows
        out = base(input_ids)
        # peft's own forward rebuilds the whole (V, H) matrix with index_copy on
        # every call (and back-propagates a dense (V, H) gradient); swapping the
        # few trainable rows in after the lookup gives the same values for less.
        for k, token in enumerate(index.tolist()):
            out = torch.where((input_ids == token).unsqueeze(-1), delta[k].to(out.dtype), out)
        return out

    def hidden_states(
        self, inputs_embeds: torch.Tensor, attention_mask: torch.Tensor
    ) -> torch.Tensor:
        """Last-layer hidden states (after the final norm) from the decoder stack only.

        No vocabulary logits are computed.  Positions count real tokens only, so
        left- and right-padded batches give the same states for real tokens.

        Args:
            inputs_embeds: (B, T, H) float.
            attention_mask: (B, T), 1 for real tokens and 0 for padding.

        Returns:
            (B, T, H), what ``lm_head`` consumes.
        """
        mask = attention_mask.to(device=inputs_embeds.device, dtype=torch.long)
        position_ids = (mask.cumsum(-1) - 1).clamp(min=0)
        out = self._hf.get_decoder()(
            inputs_embeds=inputs_embeds,
            attention_mask=mask,
            position_ids=position_ids,
            use_cache=False,
        )
        return out.last_hidden_state

    def logits(self, hidden: torch.Tensor) -> torch.Tensor:
        """``lm_head`` on selected hidden states.

        Args:
            hidden: (M, H) (or any (..., H)).

        Returns:
            (M, V) vocabulary logits.
        """
        module = self._hf.get_output_embeddings()
        rows = _token_rows(module)
        if rows is None:
            return module(hidden)
        base, index, delta = rows
        logits = base(hidden)
        # As in embed(): only the trainable rows' columns are recomputed.
        cols = hidden @ delta.to(hidden.dtype).T
        if base.bias is not None:
            cols = cols + base.bias[index]
        return logits.index_copy(-1, index.to(logits.device), cols.to(logits.dtype))

    @torch.no_grad()
    def generate(
        self,
        inputs_embeds: torch.Tensor,
        attention_mask: torch.Tensor | None = None,
        max_new_tokens: int = 16,
    ) -> list[int]:
        """Greedy decoding from embeddings (deterministic; eval mode for the call).

        Args:
            inputs_embeds: (1, T, H), e.g. a prompt with spliced point tokens.
            attention_mask: (1, T) or None (all real).
            max_new_tokens: the most tokens to generate.

        Returns:
            The new token ids, stopping before the end-of-sequence token.
        """
        return self._greedy(inputs_embeds, attention_mask, max_new_tokens, want_hidden=False)[0]

    @torch.no_grad()
    def generate_with_hidden(
        self,
        inputs_embeds: torch.Tensor,
        attention_mask: torch.Tensor | None = None,
        max_new_tokens: int = 16,
    ) -> tuple[list[int], torch.Tensor]:
        """Greedy decoding that also returns each new token's last-layer hidden state.

        ``hidden[i]`` is the state at the position where new token ``i`` is the
        input, i.e. what :meth:`hidden_states` gives there on the whole sequence:
        at a generated ``<AFF>`` it is the state the mask decoder reads.

        Args:
            inputs_embeds: (1, T, H).
            attention_mask: (1, T) or None (all real).
            max_new_tokens: the most tokens to generate.

        Returns:
            (ids, hidden): N new token ids (without end-of-sequence) and (N, H).
        """
        ids, hidden = self._greedy(inputs_embeds, attention_mask, max_new_tokens, want_hidden=True)
        return ids, hidden

    def _greedy(
        self,
        inputs_embeds: torch.Tensor,
        attention_mask: torch.Tensor | None,
        max_new_tokens: int,
        *,
        want_hidden: bool,
    ) -> tuple[list[int], torch.Tensor]:
        # A loop of our own rather than HF generate(): it reuses embed()/logits()
        # (peft's token adapter would rebuild two (V, H) matrices per step) and
        # exposes the hidden states; it matches HF greedy decoding (tested).
        if inputs_embeds.ndim != 3 or inputs_embeds.shape[0] != 1:
            raise ValueError(
                f"generate expects inputs_embeds of shape (1, T, H), got {tuple(inputs_embeds.shape)}"
            )
        if max_new_tokens < 1:
            raise ValueError(f"max_new_tokens must be >= 1, got {max_new_tokens!r}")
        device = inputs_embeds.device
        if attention_mask is None:
            attention_mask = torch.ones(inputs_embeds.shape[:2], dtype=torch.long, device=device)
        mask = attention_mask.to(device=device, dtype=torch.long)
        eos = self.tokenizer.eos_token_id
        decoder = self._hf.get_decoder()
        was_training = self.model.training
        self.model.eval()  # LoRA dropout would make greedy decoding random
        ids: list[int] = []
        states: list[torch.Tensor] = []
        cache = {_cache_kwarg(decoder): _new_cache(self._hf.config)}  # filled in place
        try:
            out = decoder(
                inputs_embeds=inputs_embeds,
                attention_mask=mask,
                position_ids=(mask.cumsum(-1) - 1).clamp(min=0),
                use_cache=True,
                **cache,
            )
            last = out.last_hidden_state[:, -1]
            while True:
                token = int(self.logits(last).argmax(-1)[0])
                if token == eos:
                    break
                ids.append(token)
                if len(ids) == max_new_tokens and not want_hidden:
                    break
                mask = torch.cat([mask, mask.new_ones(1, 1)], dim=1)
                out = decoder(
                    inputs_embeds=self.embed(torch.tensor([[token]], device=device)),
                    attention_mask=mask,
                    position_ids=mask.sum(-1, keepdim=True) - 1,
                    use_cache=True,
                    **cache,
                )
                last = out.last_hidden_state[:, -1]
                states.append(last[0])
                if len(ids) == max_new_tokens:
                    break
        finally:
            self.model.train(was_training)
        hidden = torch.stack(states) if states else inputs_embeds.new_zeros(0, self.hidden_size)
        return ids, hidden

    # -- training

    def parameters_to_train(self) -> list[nn.Parameter]:
        """The trainable parameters: LoRA weights and the ``<AFF>`` rows."""
        return [p for p in self.model.parameters() if p.requires_grad]

    def trainable_state_dict(self) -> dict[str, torch.Tensor]:
        """Detached copies of the trainable parameters, by name (a few MB at most)."""
        return {n: p.detach().clone() for n, p in self.model.named_parameters() if p.requires_grad}

    def load_trainable_state_dict(self, state_dict: Mapping[str, torch.Tensor]) -> None:
        """Loads what :meth:`trainable_state_dict` returned, strictly.

        Raises:
            StateMismatchError (a KeyError and a ValueError): a key missing or
                unexpected; ValueError: a shape different (nothing is loaded then).
        """
        params = {n: p for n, p in self.model.named_parameters() if p.requires_grad}
        check_state(
            params, state_dict, what=f"trainable state dict of this LLM ({self.config.backend!r})"
        )
        with torch.no_grad():
            for n, p in params.items():
                p.copy_(state_dict[n].to(device=p.device, dtype=p.dtype))
