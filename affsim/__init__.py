"""affsim: a MuJoCo benchmark for language-driven 3D affordance detection.

The core library: vocabulary, procedural objects, importers, datasets, scenes,
sensors, primitives and scoring.  It imports neither torch nor gymnasium.
"""

__version__ = "0.1.0"
