"""The RL baselines' policy features: a small PointNet over an affsim observation."""

from __future__ import annotations

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from affsim.envs.actions import WORKSPACE_MARGIN, WORKSPACE_SCALE
from affsim.envs.grasp_control_config import GRIPPER_KEYS

REL_SCALE = 0.1  # m: points relative to the TCP are divided by this (unit ~ a hand's reach)


class PointNetExtractor(BaseFeaturesExtractor):
    """PointNet features of an affsim observation: points [+ scores] [+ gripper state].

    Per point: its position in the episode's workspace frame (the cloud's box
    grown as in :class:`affsim.envs.actions.Workspace`, so it matches the action
    coordinates of Touch-v0), with a gripper also its offset from the TCP
    (``/ REL_SCALE``), with scores also its score.  A shared MLP, then max
    pooling (and, with scores, a score-weighted mean: the region's own
    summary), then the gripper state (TCP in workspace frame, approach,
    closing axis, opening / 8 cm).

    Args:
        observation_space: the (EncodeInstruction-wrapped) Dict space.
        width: hidden width of the per-point MLP (its output is 2 x width).
        features_dim: output size.
    """

    def __init__(
        self, observation_space: spaces.Dict, width: int = 32, features_dim: int = 64
    ) -> None:
        super().__init__(observation_space, features_dim)
        keys = set(observation_space.spaces)
        self.gripper = set(GRIPPER_KEYS) <= keys
        self.scores = "scores" in keys
        if self.gripper:
            self.max_opening = float(observation_space["gripper_opening"].high[0])
        in_ch = 3 + 3 * self.gripper + self.scores
        self.point_mlp = nn.Sequential(
            nn.Linear(in_ch, width), nn.ReLU(), nn.Linear(width, 2 * width), nn.ReLU()
        )
        pooled = 2 * width * (1 + self.scores)
        self.head = nn.Sequential(nn.Linear(pooled + 10 * self.gripper, features_dim), nn.ReLU())

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """``obs["points"]`` (B, N, 3) [, scores (B, N), gripper_*] -> (B, features_dim)."""
        p = obs["points"]
        lo, hi = p.amin(dim=1, keepdim=True), p.amax(dim=1, keepdim=True)
        centre = 0.5 * (lo + hi)
        half = 0.5 * (hi - lo) * WORKSPACE_SCALE + WORKSPACE_MARGIN
        feats = [(p - centre) / half]
        if self.gripper:
            tcp = obs["gripper_position"].unsqueeze(1)
            feats.append((p - tcp) / REL_SCALE)
        if self.scores:
            feats.append(obs["scores"].unsqueeze(-1))
        x = self.point_mlp(torch.cat(feats, dim=-1))  # (B, N, 2w)
        pooled = [x.amax(dim=1)]
        if self.scores:
            w = obs["scores"].unsqueeze(-1)
            pooled.append((w * x).sum(dim=1) / w.sum(dim=1).clamp_min(1e-6))
        if self.gripper:
            tcp = obs["gripper_position"]
            pooled += [
                (tcp - centre[:, 0]) / half[:, 0],
                obs["gripper_approach"],
                obs["gripper_closing_axis"],
                obs["gripper_opening"] / self.max_opening,
            ]
        return self.head(torch.cat(pooled, dim=-1))
