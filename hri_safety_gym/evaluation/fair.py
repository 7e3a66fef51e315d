"""Fair comparison of GVM-SI with AVM (dissertation section 4.3.1).

GVM-SI's parameters are fitted so that its end-effector speed profile on the simple approach to a
motionless human (``HRISafety/TC5-v1``, ``variant="approach"``) matches AVM's (M-4): "the
Sigmoid and Gaussian parameters of GVM-SI are modified until the robot is able to complete a
simple motion in a similar way to AVM" (start the restriction at the same time, then reduce the
speed with similar profiles).

What is fitted: case (ii)'s sigmoid slope beta and Gaussian width C. With a motionless human the
worst human action always accelerates toward the robot, so every evaluated state is approaching
(case (ii), or case (i) once the WHA reaches the robot); case (iii) is not identified by this
motion and keeps its calibrated values. The Gaussian stays centred at contact (B = 0) with unit
height (A = 1), since only beta * A enters DS. The threshold stays at the dissertation's
zeta_SI = -0.8 (section 4.3.4 uses it with the fair parameters): for case (ii), SI > zeta is
``beta / 2 m |v_rel| f_G(d) < atanh(-zeta)``, so freeing zeta as well would only rescale beta.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import gymnasium as gym
import numpy as np

from hri_safety_gym.errors import ParameterError
from hri_safety_gym.evaluation.rollout import steps
from hri_safety_gym.safety import DSCase, SafetyIndex, SIParams
from hri_safety_gym.safety.perception import nearest_human_point
from hri_safety_gym.wrappers import AVM, GVM, read_safety_state

FAIR_ENV = "HRISafety/TC5-v1"
"""The fair comparison's env (its ``variant="approach"``)."""
DEFAULT_THRESHOLD = SafetyIndex.default_threshold
"""zeta_SI of the fair comparison (-0.8)."""
BETA_RANGE = (0.5, 12.0)
"""Bounds of case (ii)'s beta searched by :func:`calibrate_fair` (1/(N s))."""
WIDTH_RANGE = (0.03, 0.4)
"""Bounds of case (ii)'s Gaussian width C searched by :func:`calibrate_fair` (m)."""

Wrap = Callable[[gym.Env], gym.Env]


@dataclass(frozen=True)
class SpeedProfile:
    """Per-step end-effector profile of one episode.

    Attributes:
        time: simulated time (s).
        speed: end-effector speed (m/s).
        scale: the scaler the filter applied (1 without a filter).
        clearance: end-effector clearance to the human (m).
    """

    time: np.ndarray
    speed: np.ndarray
    scale: np.ndarray
    clearance: np.ndarray

    @property
    def onset(self) -> tuple[float, float]:
        """Time (s) and end-effector clearance (m) of the first restricted step (scale < 1);
        (nan, nan) if the filter never restricts."""
        restricted = np.flatnonzero(self.scale < 1.0)
        if not restricted.size:
            return math.nan, math.nan
        return float(self.time[restricted[0]]), float(self.clearance[restricted[0]])


@dataclass(frozen=True)
class FairFit:
    """Result of :func:`calibrate_fair`.

    Attributes:
        params, threshold: the fitted SI parameters and zeta_SI.
        error_before, error_after: RMS speed error (m/s) of the start and of the fit.
        evaluations: episodes run for the fit (the reference excluded).
        reference, start, fitted: the speed profiles of M-4, of GVM-SI at the start and fitted.
    """

    params: SIParams
    threshold: float
    error_before: float
    error_after: float
    evaluations: int
    reference: SpeedProfile
    start: SpeedProfile
    fitted: SpeedProfile


def gvm_si(params: SIParams, threshold: float = DEFAULT_THRESHOLD, apply: bool = True) -> Wrap:
    """A wrapper factory for GVM-SI with these parameters (``apply=False``: compute only)."""

    return lambda env: GVM(env, SafetyIndex(params), threshold=threshold, method="GVM-SI",
                           apply=apply)


def avm(apply: bool = True) -> Wrap:
    """A wrapper factory for M-4 with the dissertation's AVM parameters."""

    return lambda env: AVM(env, apply=apply)


def speed_profile(wrap: Wrap, variant: str = "approach", seed: int = 0,
                  max_seconds: float = 8.0) -> SpeedProfile:
    """One episode of TC-5 (``variant``) under ``wrap`` driven by the trajectory policy, cut at
    ``max_seconds`` of simulated time."""

    env = wrap(gym.make(FAIR_ENV, variant=variant, max_episode_seconds=max_seconds))
    ee = env.unwrapped.sim.point_names.index("r_ee")
    rows = []
    for step in steps(env, seed=seed):
        clearance, _ = nearest_human_point(read_safety_state(env), ee)
        info = step.info
        rows.append((info["time"], info["hri"]["ee_speed"],
                     (info.get("filter") or {}).get("scale", 1.0), clearance))
    env.close()
    return SpeedProfile(*np.array(rows).T)


def profile_error(profile: SpeedProfile, reference: SpeedProfile) -> float:
    """RMS (m/s) of the speed difference on the reference's time steps; a profile that ended
    earlier (its task done) counts as standing still."""
    speed = np.interp(reference.time, profile.time, profile.speed, right=0.0)
    return float(np.sqrt(np.mean((speed - reference.speed) ** 2)))


def with_case_ii(params: SIParams, beta: float, width: float) -> SIParams:
    """``params`` with case (ii)'s beta (1/(N s)) and Gaussian width (m) replaced."""
    return replace(params, case_ii=replace(params.case_ii, beta=beta, width=width))


class _BudgetExhaustedError(Exception):
    """The evaluation budget of :func:`calibrate_fair` is spent."""


def calibrate_fair(evaluations: int = 80, start: SIParams | None = None,
                   threshold: float = DEFAULT_THRESHOLD, seed: int = 0,
                   log: Callable[[str], None] | None = None) -> FairFit:
    """Fit case (ii)'s beta and width so GVM-SI's speed profile on the approach matches M-4's.

    A log-spaced grid over :data:`BETA_RANGE` x :data:`WIDTH_RANGE` (about a third of the budget)
    is followed by Nelder-Mead (scipy) in log space from the best point so far. The starting
    parameters are evaluated first and the best evaluated point is returned, so the fit is never
    worse than ``start`` on the objective (:func:`profile_error`).

    Args:
        evaluations: episodes to spend (>= 1), each ~4 s simulated.
        start: the starting parameters (the library's defaults when None).
        threshold: zeta_SI (kept fixed).
        seed: the episodes' seed.
        log: called with a line per evaluation (None: silent).
    """
    from scipy.optimize import minimize

    if evaluations < 1:
        raise ParameterError(f"evaluations must be >= 1, got {evaluations}")
    start = SIParams() if start is None else start
    reference = speed_profile(avm(), seed=seed)
    horizon = float(reference.time[-1]) + 1e-9     # GVM-SI episodes are cut where M-4 finished
    best: dict[str, object] = {}
    trials: dict[tuple[float, float], float] = {}

    def objective(x: np.ndarray) -> float:
        key = (round(float(x[0]), 6), round(float(x[1]), 6))
        if key in trials:
            return trials[key]
        if len(trials) >= evaluations:
            raise _BudgetExhaustedError
        params = with_case_ii(start, math.exp(key[0]), math.exp(key[1]))
        profile = speed_profile(gvm_si(params, threshold), seed=seed, max_seconds=horizon)
        trials[key] = error = profile_error(profile, reference)
        if not best or error < best["error"]:
            best.update(error=error, params=params, profile=profile, x=np.array(key))
        if log is not None:
            log(f"[{len(trials):3d}/{evaluations}] beta {math.exp(key[0]):7.3f} "
                f"width {math.exp(key[1]):6.3f} m -> RMS {error:.4f} m/s")
        return error

    x0 = np.log([start.case_ii.beta, start.case_ii.width])
    n_grid = max(1, int(math.sqrt((evaluations - 1) / 3)))
    try:
        objective(x0)
        error_before, start_profile = best["error"], best["profile"]
        for b in np.linspace(*np.log(BETA_RANGE), n_grid + 2)[1:-1]:
            for w in np.linspace(*np.log(WIDTH_RANGE), n_grid + 2)[1:-1]:
                objective(np.array([b, w]))
        x = best["x"]
        minimize(objective, x, method="Nelder-Mead",
                 options={"initial_simplex": np.vstack([x, x + 0.3 * np.eye(2)]),
                          "xatol": 0.01, "fatol": 1e-4, "maxfev": evaluations})
    except _BudgetExhaustedError:
        pass
    return FairFit(best["params"], threshold, error_before, best["error"], len(trials),
                   reference, start_profile, best["profile"])


def save_si_params(path: str | Path, params: SIParams, threshold: float) -> Path:
    """Write SI parameters and zeta_SI as JSON (distances m, speeds m/s, masses kg)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"threshold": threshold, "si_params": asdict(params)}, indent=2)
                    + "\n")
    return path


def load_si_params(path: str | Path) -> tuple[SIParams, float]:
    """(SI parameters, zeta_SI) from a :func:`save_si_params` file.

    Raises:
        ParameterError: a file that is not such JSON (or has invalid values).
    """
    try:
        data = json.loads(Path(path).read_text())
        fields = dict(data["si_params"])
        cases = {k: DSCase(**fields.pop(k)) for k in ("case_ii", "case_iii")}
        return SIParams(**fields, **cases), float(data["threshold"])
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ParameterError(f"{path}: not a GVM-SI parameter file ({err})") from err


def add_calibrate_fair_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The options of ``calibrate-fair``: ``--out FILE``, ``--evaluations N``, ``--seed S``."""
    parser.add_argument("--out", default="si_params_fair.json",
                        help="where to write the fitted parameters (JSON; evaluate --si-params)")
    parser.add_argument("--evaluations", type=int, default=80,
                        help="episodes to spend on the fit (each ~4 s simulated)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the episodes")
    return parser


def run_calibrate_fair(args: argparse.Namespace) -> int:
    """``calibrate-fair``: fit, print the parameters, the profile errors and the restriction
    onsets (approach and TC-5), write ``args.out``."""
    fit = calibrate_fair(args.evaluations, seed=args.seed, log=print)
    case = fit.params.case_ii
    print(f"case (ii): beta {case.beta:.4f} 1/(N s), width C {case.width:.4f} m "
          f"(A {case.height}, B {case.center} m); threshold {fit.threshold}")
    print(f"profile error (RMS speed difference to M-4): {fit.error_before:.4f} m/s before, "
          f"{fit.error_after:.4f} m/s after ({fit.evaluations} episodes)")
    tc5 = {name: speed_profile(wrap, variant="standard", seed=args.seed)
           for name, wrap in (("M-4", avm()), ("GVM-SI", gvm_si(fit.params, fit.threshold)))}
    for label, profiles in (("approach", {"M-4": fit.reference, "GVM-SI": fit.fitted}),
                            ("TC-5", tc5)):
        onsets = ", ".join(f"{name} {p.onset[0]:.2f} s at {p.onset[1]:.3f} m"
                           for name, p in profiles.items())
        print(f"restriction onset on {label}: {onsets}")
    print(f"wrote {save_si_params(args.out, fit.params, fit.threshold)}")
    return 0
