"""Literal implementations of the dissertation's equations and algorithms, written for clarity
(loops, gradient descent, linear scans), to check the fast library against."""
