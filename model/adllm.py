"""3D-AffordanceLLM (3D-ADLLM): an LLM that answers "Sure, it is <AFF>." and a
decoder that turns the <AFF> hidden state into a per-point mask.

Pipeline for a batch of clouds (B, N, 3) and questions:

1. the point encoder f_pe (Point-BERT style) gives 1 + m point tokens, and the
   projector maps them to the LLM's width;
2. the LLM reads ``[chat prefix][point tokens][question, assistant header]
   [answer]``; the answer is "Sure, it is <AFF>." plus the end-of-turn token;
3. the last-layer hidden state at the <AFF> position is standardised
   (``aff_norm``) and projected by an MLP to the decoder's width (the prompt
   token);
4. the point backbone f_PB gives dense per-point features and the Affordance
   Decoder f_AFD decodes the prompt against them into mask logits (B, N);
5. the label route (``label_route``): an affordance head reads the prompt
   (18 logits) and its softmax weighs the segmenter's dense label maps (the
   backbone's per-point logits of the 18 affordances, :mod:`affsim.model.rops`),
   which are added to the decoder's logits.

Loss: text cross-entropy on the answer tokens only (the vocabulary projection is
applied to those positions alone, never to the prompt and point tokens) plus
the weighted BCE + Dice mask loss (:mod:`affsim.model.losses`), the affordance head's
cross-entropy and the dense label loss.

Why the route, measured on this machine (all 23 categories, the prompt path
exactly the paper's otherwise): after 200 IRAS steps from a ROPS checkpoint
the paper's path alone gave val mIoU^i 3.3% and the same mask for every
question (mean IoU 0.90 between the masks of two affordances of one shape;
ground truth 0.09), because a randomly initialised <AFF> projection gives the
ROPS decoder prompts it has never seen and it learns to read them only slowly.
The route lets the mask follow the question as soon as the affordance head
separates the questions.  Every path to the mask still starts at the <AFF>
hidden state and meets the dense point features; ``label_route=False`` (and
``affordance_weight=0`` in training) is the paper's model exactly.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import lru_cache

import torch
import torch.nn.functional as F
from torch import nn

from affsim.model.backbones.point_bert import PointBertConfig, PointBertEncoder
from affsim.model.llm import SYSTEM_PROMPT, LlmConfig, load_llm
from affsim.model.rops import PointSegmenter, SegmenterConfig, mlp
from affsim.model.state import load_parts_state_dict, parts_state_dict
from affsim.vocab import NUM_AFFORDANCES

POINT_PLACEHOLDER = "<point_cloud>"  # where the point tokens go in the user turn
IGNORE = -100


@dataclass(frozen=True)
class AdllmConfig:
    """Everything that shapes a 3D-ADLLM."""

    llm: LlmConfig = field(default_factory=LlmConfig)
    point_encoder: PointBertConfig = field(default_factory=PointBertConfig)
    segmenter: SegmenterConfig = field(default_factory=SegmenterConfig)
    # The chat's system message; None keeps the chat template's own default.
    system_prompt: str | None = SYSTEM_PROMPT
    # An 18-way affordance classifier on the <AFF> prompt token, trained beside
    # the mask (see AffordanceLLM).
    affordance_head: bool = True
    # Standardise the <AFF> hidden state (BatchNorm1d) before its projection.
    aff_norm: bool = True
    # Layer-normalise the projected point tokens to the word embeddings' scale.
    point_token_norm: bool = True
    # Add to the decoder's logits the segmenter's dense label maps weighted by
    # the affordance head's softmax (see AffordanceLLM); needs both heads.
    label_route: bool = True

    def __post_init__(self) -> None:
        if self.label_route and not (self.affordance_head and self.segmenter.dense_head):
            raise ValueError(
                "label_route needs affordance_head=True and segmenter.dense_head=True; "
                "turn it off for a model without them"
            )

    def to_dict(self) -> dict:
        return {
            "llm": self.llm.to_dict(),
            "point_encoder": asdict(self.point_encoder),
            "segmenter": self.segmenter.to_dict(),
            "system_prompt": self.system_prompt,
            "affordance_head": self.affordance_head,
            "label_route": self.label_route,
            "aff_norm": self.aff_norm,
            "point_token_norm": self.point_token_norm,
        }

    @classmethod
    def from_dict(cls, d: dict) -> AdllmConfig:
        """A stored config; keys it lacks predate their field (legacy values)."""
        pe = dict(d["point_encoder"])
        return cls(
            llm=LlmConfig.from_dict(d["llm"]),
            point_encoder=PointBertConfig(**pe),
            segmenter=SegmenterConfig.from_dict(d["segmenter"]),
            system_prompt=d.get("system_prompt"),
            affordance_head=bool(d.get("affordance_head", False)),
            label_route=bool(d.get("label_route", False)),
            aff_norm=bool(d.get("aff_norm", False)),
            point_token_norm=bool(d.get("point_token_norm", False)),
        )


@dataclass(frozen=True, eq=False)
class AdllmOutput:
    """What one forward pass gives.

    Attributes:
        mask_logits: (B, N).
        text_loss: scalar cross-entropy of the answer tokens (None when not computed).
        aff_hidden: (B, H) the <AFF> hidden states.
        affordance_logits: (B, 18) the affordance head's logits (None without it).
        dense_logits: (B, N, 18) the segmenter's dense label logits (None without).
    """

    mask_logits: torch.Tensor
    text_loss: torch.Tensor | None
    aff_hidden: torch.Tensor
    affordance_logits: torch.Tensor | None = None
    dense_logits: torch.Tensor | None = None


class AffordanceLLM(nn.Module):
    """The 3D-ADLLM model; see the module docstring.

    Trainable: point encoder, projector, backbone, decoder, <AFF> projection,
    the LLM's LoRA weights and <AFF> embedding rows.  The LLM's base weights
    stay frozen and are not part of :meth:`trainable_state_dict`.
    """

    def __init__(self, cfg: AdllmConfig, *, device: torch.device | str = "cpu") -> None:
        super().__init__()
        self.cfg = cfg
        self.bundle = load_llm(cfg.llm, device=device)
        self.llm = self.bundle.model  # a submodule, so .to() and .train() reach it
        h = self.bundle.hidden_size
        self.point_encoder = PointBertEncoder(cfg.point_encoder)
        self.projector = mlp(self.point_encoder.out_dim, h, h)
        # Why: nothing bounds the projector's output, and in 300 IRAS steps the
        # point tokens' norm grew from 4.8 to 33 while SmolLM2's word
        # embeddings have norm ~2.9, so 33 point tokens outweighed the
        # question in every attention layer.  A LayerNorm whose gain starts at
        # the embeddings' RMS keeps them on the words' scale.
        self.point_norm = nn.LayerNorm(h) if cfg.point_token_norm else nn.Identity()
        if cfg.point_token_norm:
            with torch.no_grad():
                ids = torch.arange(min(4096, len(self.bundle.tokenizer)), device=self.bundle.device)
                rows = self.bundle.embed(ids[None])[0]
                self.point_norm.weight.fill_(float(rows.float().pow(2).mean().sqrt()))
        self.segmenter = PointSegmenter(cfg.segmenter)
        # Why a norm: the pretrained LLM's <AFF> states share one large
        # component (cosine 0.98-0.99 between questions), so the asked
        # affordance sits in a 1-2% residual.  Measured on 384 training items
        # of all 23 categories with the untrained LoRA: a linear probe on the
        # raw states reached 35% test accuracy over the 18 affordances after
        # 300 Adam steps, on standardised states 68% (44% after 50 steps).
        self.aff_norm = nn.BatchNorm1d(h) if cfg.aff_norm else nn.Identity()
        self.aff_proj = mlp(h, h, cfg.segmenter.decoder_dim)
        # Why a classifier on the prompt: the answer before <AFF> ("Sure, it
        # is") is the same for every question, so the answer loss teaches the
        # <AFF> state nothing about the question, and early in training the
        # mask loss is met as well by one mask per shape (the union of its
        # regions).  The pretrained LLM's <AFF> states differ by 1-2% between
        # questions; this head gives LoRA, the <AFF> row and the projection a
        # direct signal to carry the asked affordance into the prompt.  With
        # the label route its softmax also weighs the segmenter's dense label
        # maps into the mask (module docstring).
        self.affordance_head = (
            nn.Linear(cfg.segmenter.decoder_dim, NUM_AFFORDANCES) if cfg.affordance_head else None
        )
        self.to(device)
        tok = self.bundle.tokenizer
        before, after = self.bundle.chat_prompt(
            f"{POINT_PLACEHOLDER}\n{{q}}", system=cfg.system_prompt
        ).split(POINT_PLACEHOLDER)
        if "{q}" not in after:
            raise ValueError("the chat template moved the question before the point tokens")
        self._prefix_ids = self._ids(before)
        self._after_template = after
        eos = tok.eos_token_id
        self._answer_ids = self._ids(self.bundle.answer) + ([eos] if eos is not None else [])
        self._tokenize = lru_cache(maxsize=8192)(
            lambda q: tuple(self._ids(after.replace("{q}", q)))
        )

    # ------------------------------------------------------------------ parts
    def _ids(self, text: str) -> list[int]:
        return list(self.bundle.tokenizer(text, add_special_tokens=False)["input_ids"])

    @property
    def trained_parts(self) -> dict[str, nn.Module]:
        """The non-LLM modules that training updates, by checkpoint prefix."""
        parts = {
            "point_encoder": self.point_encoder,
            "projector": self.projector,
            "segmenter": self.segmenter,
            "aff_proj": self.aff_proj,
        }
        if self.cfg.aff_norm:
            parts["aff_norm"] = self.aff_norm
        if self.cfg.point_token_norm:
            parts["point_norm"] = self.point_norm
        if self.affordance_head is not None:
            parts["affordance_head"] = self.affordance_head
        return parts

    def parameters_to_train(self) -> list[nn.Parameter]:
        params = [p for m in self.trained_parts.values() for p in m.parameters()]
        return params + list(self.bundle.parameters_to_train())

    def trainable_state_dict(self) -> dict[str, torch.Tensor]:
        """Trained weights only (LoRA, <AFF> rows, encoder, projector, segmenter, aff_proj)."""
        state = parts_state_dict(self.trained_parts)
        state.update({f"llm.{k}": v for k, v in self.bundle.trainable_state_dict().items()})
        return state

    def load_trainable_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        """Inverse of :meth:`trainable_state_dict`; any missing or unexpected key raises."""
        llm = {k[4:]: v for k, v in state.items() if k.startswith("llm.")}
        rest = {k: v for k, v in state.items() if not k.startswith("llm.")}
        load_parts_state_dict(self.trained_parts, rest, what="3D-ADLLM checkpoint")
        self.bundle.load_trainable_state_dict(llm)

    # -------------------------------------------------------------- sequences
    def _sequences(
        self, questions: list[str], answers: list[list[int]] | None, n_point_tokens: int
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, int]:
        """Token ids (B, T) with a placeholder at the point positions, the
        attention mask (B, T), the labels (B, T) and the first point position."""
        pad = self.bundle.tokenizer.pad_token_id or 0
        rows, labels = [], []
        for i, q in enumerate(questions):
            prompt = self._prefix_ids + [pad] * n_point_tokens + list(self._tokenize(q))
            ans = answers[i] if answers is not None else []
            rows.append(prompt + ans)
            labels.append([IGNORE] * len(prompt) + ans)
        t = max(len(r) for r in rows)
        ids = torch.full((len(rows), t), pad, dtype=torch.long)
        lab = torch.full((len(rows), t), IGNORE, dtype=torch.long)
        att = torch.zeros((len(rows), t), dtype=torch.long)
        for i, (r, lb) in enumerate(zip(rows, labels, strict=True)):
            ids[i, : len(r)] = torch.tensor(r)
            lab[i, : len(lb)] = torch.tensor(lb)
            att[i, : len(r)] = 1
        return ids, att, lab, len(self._prefix_ids)

    def _embed(
        self, xyz: torch.Tensor, ids: torch.Tensor, start: int, cloud: torch.Tensor | None = None
    ) -> torch.Tensor:
        device = xyz.device
        embeds = self.bundle.embed(ids.to(device))
        point_tokens = self.point_norm(self.projector(self.point_encoder(xyz))).to(embeds.dtype)
        if cloud is not None:
            point_tokens = point_tokens[cloud]
        p = point_tokens.shape[1]
        return torch.cat([embeds[:, :start], point_tokens, embeds[:, start + p :]], dim=1)

    # ---------------------------------------------------------------- forward
    def forward(
        self,
        xyz: torch.Tensor,
        questions: list[str],
        with_answer: bool = True,
        cloud: torch.Tensor | None = None,
        text_loss: bool = True,
    ) -> AdllmOutput:
        """Teacher-forced pass with the target answer.

        Args:
            xyz: (B, N, 3) normalised points, or (C, N, 3) distinct clouds with ``cloud``.
            questions: B instructions.
            with_answer: append the target answer (training, and fast
                inference that forces the answer instead of generating it).
            cloud: (B,) long, the cloud each question asks about; the point
                encoder and the backbone then run once per cloud.
            text_loss: compute the answer's cross-entropy (False for
                inference: the vocabulary projection was 15% of a query).
        """
        device = xyz.device
        n_tok = 1 + self.cfg.point_encoder.num_groups
        answers = [self._answer_ids] * len(questions) if with_answer else None
        ids, att, lab, start = self._sequences(questions, answers, n_tok)
        hidden = self.bundle.hidden_states(self._embed(xyz, ids, start, cloud), att.to(device))
        ids, lab = ids.to(device), lab.to(device)
        aff_pos = (ids == self.bundle.aff_token_id) & (lab != IGNORE)
        if not bool((aff_pos.sum(1) == 1).all()):
            raise RuntimeError("every sequence must hold exactly one <AFF> in its answer")
        aff_hidden = hidden[aff_pos]  # (B, H)
        loss = None
        if text_loss:
            # Next-token targets: position t predicts token t+1; only answer tokens count.
            targets = lab[:, 1:]
            pick = targets != IGNORE
            logits = self.bundle.logits(hidden[:, :-1][pick]).float()
            loss = F.cross_entropy(logits, targets[pick])
        prompt = self.aff_proj(self.aff_norm(aff_hidden.to(xyz.dtype)))
        return self._decode(xyz, prompt, cloud, loss, aff_hidden)

    def _decode(
        self,
        xyz: torch.Tensor,
        prompt: torch.Tensor,
        cloud: torch.Tensor | None,
        text_loss: torch.Tensor | None,
        aff_hidden: torch.Tensor,
    ) -> AdllmOutput:
        """The mask of the <AFF> prompt (B, D) on the clouds xyz (C, N, 3)."""
        seg = self.segmenter.segment(xyz, prompt[:, None], cloud)
        aff_logits = None if self.affordance_head is None else self.affordance_head(prompt)
        logits = seg.mask_logits
        if self.cfg.label_route:
            dense = seg.dense_logits if cloud is None else seg.dense_logits[cloud]
            weights = aff_logits.softmax(dim=-1)  # (B, 18)
            logits = logits + torch.einsum("ba,bna->bn", weights, dense)
        return AdllmOutput(
            mask_logits=logits,
            text_loss=text_loss,
            aff_hidden=aff_hidden,
            affordance_logits=aff_logits,
            dense_logits=seg.dense_logits,
        )

    @torch.no_grad()
    def answer(
        self, xyz: torch.Tensor, question: str, max_new_tokens: int = 16
    ) -> tuple[torch.Tensor, str, bool]:
        """Generate the answer greedily, then decode the mask from its <AFF>.

        Args:
            xyz: (1, N, 3) normalised points.
            question: the instruction.

        Returns:
            (mask logits (N,), the generated text, whether the LLM itself
            produced <AFF>).  If it did not, the mask comes from the forced
            target answer, so a caller always gets a mask.
        """
        device = xyz.device
        n_tok = 1 + self.cfg.point_encoder.num_groups
        ids, att, _, start = self._sequences([question], None, n_tok)
        embeds = self._embed(xyz, ids, start)
        generated, hidden = self.bundle.generate_with_hidden(
            embeds, att.to(device), max_new_tokens=max_new_tokens
        )
        text = self.bundle.tokenizer.decode(generated, skip_special_tokens=False)
        aff = self.bundle.aff_token_id
        if aff not in generated:
            return self.forward(xyz, [question]).mask_logits[0], text, False
        # the state at the generated <AFF>, as a full forward pass would give it
        aff_hidden = hidden[generated.index(aff)][None]
        prompt = self.aff_proj(self.aff_norm(aff_hidden.to(xyz.dtype)))
        return self._decode(xyz, prompt, None, None, aff_hidden).mask_logits[0], text, True
