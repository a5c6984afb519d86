"""Is a newly imported object graspable?  The oracle's Grasp-v1 rate on it.

``affsim import --check`` calls :func:`oracle_grasp_check` on each object it
wrote: ``episodes`` Grasp-v1 episodes per grasp-type affordance the object
carries (grasp, wrap_grasp, lift), seeds ``seed .. seed + episodes - 1``,
with the ground-truth oracle (:class:`affsim.envs.policies.OraclePolicy`).
The oracle plans on the true region, so a low rate says the physics or the
geometry is the problem (too heavy, too wide for the 10 cm gripper, a region
with no room for the fingers), not a model.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import gymnasium as gym

from affsim.checks import check_int
from affsim.envs.objects import task_affordances
from affsim.envs.policies import OraclePolicy
from affsim.objects import LabeledObject


@dataclass(frozen=True)
class GraspCheck:
    """The oracle's grasps of one affordance of one object.

    Attributes:
        object_id: the object's id.
        affordance: the region grasped.
        successes: successful episodes.
        episodes: episodes run.
        phases: how the failed episodes ended (``info["phase"]``) -> count.
    """

    object_id: str
    affordance: str
    successes: int
    episodes: int
    phases: dict[str, int]

    @property
    def rate(self) -> float:
        return self.successes / self.episodes

    def line(self) -> str:
        """One line for the terminal."""
        fails = ", ".join(f"{k} {v}" for k, v in sorted(self.phases.items()))
        tail = f" (failures: {fails})" if fails else ""
        return (
            f"  check {self.object_id} {self.affordance}: oracle grasped it "
            f"{self.successes}/{self.episodes} in Grasp-v1{tail}"
        )


def oracle_grasp_check(
    obj: LabeledObject,
    object_id: str,
    *,
    episodes: int = 10,
    seed: int = 0,
    affordances: tuple[str, ...] = (),
) -> list[GraspCheck]:
    """The oracle's success over ``episodes`` Grasp-v1 episodes per grasp-type affordance.

    Args:
        obj: the object.
        object_id: its id (for the report).
        episodes: episodes per affordance (> 0).
        seed: episode ``i`` is ``reset(seed=seed + i)``; the oracle is seeded with it too.
        affordances: which to check; () = every grasp-type one it carries.

    Returns:
        One :class:`GraspCheck` per affordance; [] when it has no grasp-type region.
    """
    episodes = check_int("episodes", episodes, 1)
    found = task_affordances("grasp", obj)
    todo = [a for a in found if not affordances or a in affordances]
    out = []
    for aff in todo:
        env = gym.make("affsim/Grasp-v1", objects=[obj], split="all", affordances=[aff])
        wins, phases = 0, Counter()
        try:
            for i in range(episodes):
                obs, info = env.reset(seed=seed + i)
                policy = OraclePolicy(env, seed=seed + i)
                _, reward, _, _, step = env.step(policy(obs, info))
                if reward > 0:
                    wins += 1
                else:
                    phases[str(step.get("phase", "?"))] += 1
        finally:
            env.close()
        out.append(GraspCheck(object_id, aff, wins, episodes, dict(phases)))
    return out
