"""The human: the 23-segment body, its kinematics and its motion sources."""

HUMAN_KINDS: tuple[str, ...] = ("scripted", "stochastic", "replay", "none")
"""Valid values of the env's ``human=`` keyword (see ``factory.make_motion``; "none": no human
in the scene, see ``motion.absent_human``)."""
