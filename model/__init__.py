"""Affordance models (3D-AffordanceLLM and baselines), losses, metrics, training.

Imports torch; may import affsim's pure-numpy parts (vocab, dataset readers),
never mujoco, scenes or envs.  (The models arrive with the model issue.)
"""
