"""Gymnasium environments and policies for affsim.

Imports affsim and gymnasium, never torch; talks to a model only through the
Predictor protocol.  (The environments arrive with the Gymnasium issue.)
"""
