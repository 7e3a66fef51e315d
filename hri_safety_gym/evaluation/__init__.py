"""Evaluation runs beyond the dissertation's protocol (one job per module).

- :mod:`~hri_safety_gym.evaluation.stress`: a stochastic human at high irruption rates against
  the safety methods, with robot- and human-caused contacts and the ISO/TS 15066 verdicts of the
  robot's (``hri-safety-gym stress``).

The protocol's runner, report and smoke test still live in ``baselines/runner.py``,
``report.py`` and ``smoke.py``.
"""
