"""Training one PPO run and evaluating a policy on fixed val episodes."""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv
from tqdm import tqdm

from affsim.benchmarks.rl.config import EVAL_SEED, RLConfig, Run
from affsim.benchmarks.rl.policy import PointNetExtractor
from affsim.envs.wrappers import EncodeInstruction


@dataclass
class Curve:
    """Success of one run against env steps, and the random policy's on the same episodes."""

    name: str
    label: str
    env_id: str
    kwargs: dict[str, Any]
    budget: int
    episodes: int
    steps: list[int] = field(default_factory=list)
    successes: list[int] = field(default_factory=list)
    returns: list[float] = field(default_factory=list)  # mean episode return at each evaluation
    random_successes: int = 0
    random_return: float = 0.0
    train_seconds: float = 0.0
    policy_digest: str = ""  # SHA-256 (first 16 hex) of the trained policy's parameters


def make_env(env_id: str, split: str, kwargs: dict[str, Any]) -> gym.Env:
    """The env as SB3 takes it: the instruction Text as ASCII codes."""
    return EncodeInstruction(gym.make(env_id, split=split, **kwargs))


class _EnvFactory:
    """A picklable env constructor for spawned SubprocVecEnv workers (importing this
    module there imports ``envs``, which registers the ids)."""

    def __init__(self, env_id: str, kwargs: dict[str, Any]) -> None:
        self.env_id, self.kwargs = env_id, kwargs

    def __call__(self) -> gym.Env:
        return make_env(self.env_id, "train", self.kwargs)


def make_train_env(run: Run, kwargs: dict[str, Any], n_envs: int) -> VecEnv:
    fns = [_EnvFactory(run.env_id, kwargs) for _ in range(n_envs)]
    if n_envs == 1:
        return DummyVecEnv(fns)
    # Spawned, not forked: a forked child of a process that has rendered (EGL) can hang.
    return SubprocVecEnv(fns, start_method="spawn")


def evaluate(env: gym.Env, act, episodes: int) -> tuple[int, float]:
    """(successes, mean return) of ``act(obs) -> action`` on episodes ``reset(seed=EVAL_SEED + i)``."""
    wins, total = 0, 0.0
    for i in range(episodes):
        obs, _ = env.reset(seed=EVAL_SEED + i)
        while True:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total += float(reward)
            if terminated or truncated:
                break
        wins += bool(info["success"])
    return wins, total / episodes


class _Progress(BaseCallback):
    """A tqdm bar over env steps, and the success evaluations at fixed steps."""

    def __init__(self, checkpoints: list[int], on_eval, bar: tqdm) -> None:
        super().__init__()
        self.checkpoints, self.on_eval, self.bar = list(checkpoints), on_eval, bar

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        if self.checkpoints and self.num_timesteps >= self.checkpoints[0]:
            self.checkpoints.pop(0)
            self.on_eval(self.num_timesteps)
        return True


def train(run: Run, cfg: RLConfig) -> Curve:
    """PPO on ``run`` for its budget; the success curve on the val episodes."""
    budget = cfg.budget(run)
    n_steps = max(8, min(run.n_steps, budget // cfg.n_envs))
    batch = min(run.batch_size, n_steps * cfg.n_envs)
    curve = Curve(run.name, run.label, run.env_id, run.kwargs, budget, cfg.eval_episodes(run))
    kwargs = {**cfg.env_kwargs(), **run.kwargs}
    eval_env = make_env(run.env_id, "val", kwargs)
    rng = np.random.default_rng(cfg.seed)
    space = eval_env.action_space
    curve.random_successes, curve.random_return = evaluate(
        eval_env, lambda _o: rng.uniform(-1.0, 1.0, space.shape).astype(np.float32), curve.episodes
    )
    venv = make_train_env(run, kwargs, cfg.n_envs)
    model = PPO(
        "MultiInputPolicy",
        venv,
        n_steps=n_steps,
        batch_size=batch,
        n_epochs=cfg.ppo.n_epochs,
        learning_rate=cfg.ppo.learning_rate,
        gamma=run.gamma,
        gae_lambda=cfg.ppo.gae_lambda,
        policy_kwargs=cfg.ppo.policy_kwargs(PointNetExtractor),
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )
    # A logger with no outputs: SB3's default makes an empty /tmp/SB3-<date> folder
    # on every learn() (the curves are recorded by the callback instead).
    model.set_logger(Logger(folder=None, output_formats=[]))

    def on_eval(step: int) -> None:
        act = lambda o: model.predict(o, deterministic=True)[0]  # noqa: E731
        wins, ret = evaluate(eval_env, act, curve.episodes)
        curve.steps.append(int(step))
        curve.successes.append(wins)
        curve.returns.append(ret)

    on_eval(0)
    checkpoints = [round(budget * (k + 1) / cfg.evals) for k in range(cfg.evals)]
    with tqdm(total=budget, desc=run.name, unit="step", disable=not cfg.progress) as bar:
        t = time.perf_counter()
        # Evaluation time counts in train_seconds too; it is small next to the rollouts.
        model.learn(budget, callback=_Progress(checkpoints[:-1], on_eval, bar))
        curve.train_seconds = time.perf_counter() - t
    if not curve.steps or curve.steps[-1] != model.num_timesteps:
        on_eval(model.num_timesteps)  # the final policy (learn rounds up to whole rollouts)
    params = b"".join(p.detach().cpu().numpy().tobytes() for p in model.policy.parameters())
    curve.policy_digest = hashlib.sha256(params).hexdigest()[:16]
    venv.close()
    eval_env.close()
    return curve
