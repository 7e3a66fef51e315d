"""hri-safety-gym: a Gymnasium benchmark for human safety in close-proximity HRI.

Importing this package registers the ``HRISafety/*`` environment ids. It does not import mujoco;
the simulator is loaded when an environment is made.
"""

from hri_safety_gym.envs import register_envs

__version__ = "0.1.0"

register_envs()

__all__ = ["__version__", "register_envs"]
