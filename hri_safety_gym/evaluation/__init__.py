"""Evaluation: running the methods on the envs and reporting what they did (one job per module).

- :mod:`~hri_safety_gym.evaluation.rollout`: one episode, step by step (``steps``, ``rollout``).
- :mod:`~hri_safety_gym.evaluation.controllers`: the ``Controller`` and ``LoopStateful``
  protocols, callables as controllers, ``module:callable`` specs.
- :mod:`~hri_safety_gym.evaluation.runner`: every (env, method, episode) as a task, on a process
  pool or Ray; ``results.csv`` and the per-step traces (``hri-safety-gym evaluate``).
- :mod:`~hri_safety_gym.evaluation.backends`: where tasks run (this process, the local process
  pool of :mod:`~hri_safety_gym.evaluation.workers`, Ray), for the runner and falsification.
- :mod:`~hri_safety_gym.evaluation.fast_forward`: ends episodes stuck in an exact periodic loop.
- :mod:`~hri_safety_gym.evaluation.report`, :mod:`~hri_safety_gym.evaluation.plots`: the tables
  and figures of a results folder.
- :mod:`~hri_safety_gym.evaluation.smoke`: the CI safety regression check.
- :mod:`~hri_safety_gym.evaluation.stress`: a hurried stochastic human against the methods.
- :mod:`~hri_safety_gym.evaluation.falsify`: a search of the human's motion for failures of the
  methods, the worst motions kept as replayable files (``hri-safety-gym falsify``; a package:
  search space, objective, optimisers, search, outputs).
- :mod:`~hri_safety_gym.evaluation.protocol`, :mod:`~hri_safety_gym.evaluation.benchmark`: the
  frozen benchmark protocols and the scorecard of one method next to the built-in methods'
  shipped rows (``hri-safety-gym benchmark``).
- :mod:`~hri_safety_gym.evaluation.recording`: GIF / MP4 of one episode (``record``).
- :mod:`~hri_safety_gym.evaluation.fair`: the fair comparison's fit (section 4.3.1).

Importing this package imports none of them.
"""
