"""affsim: a MuJoCo benchmark for language-driven 3D affordance detection.

The core library: vocabulary, procedural objects, importers, datasets, scenes,
sensors, primitives and scoring.  It imports neither torch nor gymnasium.
"""

import os

# Headless rendering: MuJoCo reads MUJOCO_GL once, when it is first imported,
# so it must be set before any affsim module imports mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
