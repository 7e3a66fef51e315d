"""Falsification: search the human's motion for what makes a safety method fail, and keep the
worst motions as replayable test cases (``hri-safety-gym falsify``).

A search perturbs the env's own human motion within human limits (a vector of numbers is one
motion), replays every candidate as a motion file behind the method, and minimises the
episode's robustness: negative is a robot-caused contact, the method's failure. One job per
module:

- :mod:`~hri_safety_gym.evaluation.falsify.space`: the search space, vectors as perturbed
  motions and the motion files (``SearchSpace``, ``MotionFactory``, ``working_arm``).
- :mod:`~hri_safety_gym.evaluation.falsify.objective`: the robustness of an episode and the
  episode of one candidate (``RobustnessProbe``, ``energy_ratio``, ``ReplayTask``,
  ``replay``).
- :mod:`~hri_safety_gym.evaluation.falsify.optimizers`: CMA-ES and random search behind one
  ask-and-tell protocol.
- :mod:`~hri_safety_gym.evaluation.falsify.searches`: one search of an env and a method
  (``search``, ``SearchResult``, ``Candidate``).
- :mod:`~hri_safety_gym.evaluation.falsify.outputs`: the worst motions, the history, the
  convergence figure, the report's table, and the saved motions read back (``save_worst``,
  ``saved_motions``, ``motion_replay_tasks``).
- :mod:`~hri_safety_gym.evaluation.falsify.run`: the command, every search and every output
  into a folder (``run_falsify``).

The evaluations run on :class:`~hri_safety_gym.evaluation.backends.Backend` (this process, the
local process pool or Ray). Every name below is importable from this package.
"""

from hri_safety_gym.evaluation.falsify.objective import (
    RATIO_CAP,
    RATIO_FLOOR,
    ROBUSTNESS_CAP,
    ReplayTask,
    RobustnessProbe,
    energy_ratio,
    replay,
)
from hri_safety_gym.evaluation.falsify.optimizers import (
    CMA,
    OPTIMIZERS,
    SIGMA0,
    Optimizer,
    RandomSearch,
    make_optimizer,
)
from hri_safety_gym.evaluation.falsify.outputs import (
    HISTORY_FIELDS,
    REPORT_COLUMNS,
    falsify_markdown,
    motion_replay_tasks,
    motion_stem,
    plot_convergence,
    save_worst,
    saved_motions,
    summary_line,
    write_history,
)
from hri_safety_gym.evaluation.falsify.run import FALSIFY_ENVS, FALSIFY_METHODS, run_falsify
from hri_safety_gym.evaluation.falsify.searches import (
    DEFAULT_BUDGET,
    INVALID_BASE,
    N_WORST,
    Candidate,
    SearchResult,
    robustness_key,
    search,
)
from hri_safety_gym.evaluation.falsify.space import (
    DEFAULT_SECONDS,
    MAX_OFFSET,
    MOTION_RATE,
    MOTION_TAIL,
    N_KNOTS,
    N_RATES,
    MotionFactory,
    SearchSpace,
    nearest_arm,
    working_arm,
)

__all__ = [
    "CMA", "DEFAULT_BUDGET", "DEFAULT_SECONDS", "FALSIFY_ENVS", "FALSIFY_METHODS",
    "HISTORY_FIELDS", "INVALID_BASE", "MAX_OFFSET", "MOTION_RATE", "MOTION_TAIL", "N_KNOTS",
    "N_RATES", "N_WORST", "OPTIMIZERS", "RATIO_CAP", "RATIO_FLOOR", "REPORT_COLUMNS",
    "ROBUSTNESS_CAP", "SIGMA0", "Candidate", "MotionFactory", "Optimizer", "RandomSearch",
    "ReplayTask", "RobustnessProbe", "SearchResult", "SearchSpace", "energy_ratio",
    "falsify_markdown", "make_optimizer", "motion_replay_tasks", "motion_stem", "nearest_arm",
    "plot_convergence", "replay", "robustness_key", "run_falsify", "save_worst",
    "saved_motions", "search", "summary_line", "working_arm", "write_history",
]
