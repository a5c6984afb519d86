"""Gymnasium environments and policies for affsim.

Imports affsim and gymnasium, never torch; talks to a model only through the
Predictor protocol.

Importing this package registers every id of :data:`ENV_IDS` (the one-step
``affsim/Touch-v0``, ``affsim/Grasp-v0``, the multi-step
``affsim/GraspControl-v0`` and their ``-v1`` versions; the table is
:data:`affsim.envs.registration.ENVS`);
``gym.make("envs:affsim/Grasp-v0")`` does the import itself.
"""

import os

# Headless rendering: MuJoCo reads this once, when it is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

from affsim.envs.registration import ENV_IDS, make_vec, register_envs

__all__ = ["ENV_IDS", "make_vec", "register_envs"]

register_envs()
