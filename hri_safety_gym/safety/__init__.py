"""The dissertation's safety methods as a pure-numpy library (no gymnasium, no mujoco)."""

from hri_safety_gym.safety.state import SafetyState

__all__ = ["SafetyState"]
