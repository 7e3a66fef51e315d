"""Fair comparison of GVM-SI with AVM (dissertation section 4.3.1).

GVM-SI's parameters are fitted so that its end-effector speed profile on the simple approach to a
motionless human (:data:`FAIR_ENV`, ``variant="approach"``) matches AVM's (M-4): "the
Sigmoid and Gaussian parameters of GVM-SI are modified until the robot is able to complete a
simple motion in a similar way to AVM" (start the restriction at the same time, then reduce the
speed with similar profiles).

What is fitted: case (ii)'s sigmoid slope beta and Gaussian width C, and the largest human
acceleration A_h, which the text does not give (section 4.1.3 defines it as "the norm of maximum
humanly feasible acceleration"), searched within :data:`HUMAN_ACCEL_RANGE`. With a motionless
human the worst human action always accelerates toward the robot, so every evaluated state is
approaching (case (ii), or case (i) once the WHA reaches the robot); case (iii) is not identified
by this motion and keeps its Fig. 4.4 calibration. The Gaussian stays centred at contact (B = 0)
with unit height (A = 1), since only beta * A enters DS. The threshold stays at the
dissertation's zeta_SI = -0.8 (section 4.3.4 uses it with the fair parameters): for case (ii),
SI > zeta is ``beta / 2 m |v_rel| f_G(d) < atanh(-zeta)``, so freeing zeta as well would only
rescale beta. What the dissertation gives (the equations, rho, the horizon, ds_max, zeta, AVM's
D_min, D_max, V_safe, F_rec) is never fitted.

The result shipped as GVM-SI's default (``hri_safety_gym/data/si_params_fair.json``, read by
:class:`~hri_safety_gym.safety.SIParams`) was made by ``hri-safety-gym calibrate-fair --out
hri_safety_gym/data/si_params_fair.json``; the file records the command, the profile errors
and every candidate evaluated (the rejected ones included).
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import gymnasium as gym
import numpy as np

from hri_safety_gym.envs import latest_id
from hri_safety_gym.errors import ParameterError, UnknownNameError, check_choice, check_range
from hri_safety_gym.evaluation.rollout import steps
from hri_safety_gym.safety import SafetyIndex, SIParams
from hri_safety_gym.safety.geometry import GEOMETRIES
from hri_safety_gym.safety.perception import nearest_human_point
from hri_safety_gym.safety.safety_index import DSCase
from hri_safety_gym.wrappers import AVM, GVM, read_safety_state

FAIR_ENV = latest_id("TC5")
"""The fair comparison's env, the latest TC-5 (its ``variant="approach"``, the same in every
TC-5 version), whose standard case's onsets ``calibrate-fair`` also reports."""
DEFAULT_THRESHOLD = SafetyIndex.default_threshold
"""zeta_SI of the fair comparison (-0.8)."""
BETA_RANGE = (0.5, 12.0)
"""Bounds of case (ii)'s beta searched by :func:`calibrate_fair` (1/(N s))."""
WIDTH_RANGE = (0.03, 0.4)
"""Bounds of case (ii)'s Gaussian width C searched by :func:`calibrate_fair` (m)."""
HUMAN_ACCEL_RANGE = (0.5, 10.0)
"""Bounds of A_h searched by :func:`calibrate_fair` (m/s^2): the peak hand accelerations of
point-to-point reaches a person makes. A minimum-jerk reach of D metres in T seconds (Flash &
Hogan 1985, the model of natural human reaching) peaks at 10 / sqrt(3) D / T^2: 0.5 m/s^2 for a
slow 0.2 m reach in 1.5 s, 9.2 m/s^2 for a quick 0.4 m reach in 0.5 s (design.md's appendix:
natural reaches peak at about 1.5 m/s and 9 m/s^2). A_h is a bound the method assumes, not a
measurement, so any value in this range is one a person can produce; the fit picks it."""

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
        geometry: the distance definition both methods used.
        trials: every evaluated candidate as (beta 1/(N s), width m, A_h m/s^2, RMS error m/s),
            best first (all but the first are the rejected candidates).
    """

    params: SIParams
    threshold: float
    error_before: float
    error_after: float
    evaluations: int
    reference: SpeedProfile
    start: SpeedProfile
    fitted: SpeedProfile
    geometry: str = "surface"
    trials: tuple[tuple[float, float, float, float], ...] = ()


def gvm_si(params: SIParams, threshold: float = DEFAULT_THRESHOLD, apply: bool = True,
           geometry: str = "surface") -> Wrap:
    """A wrapper factory for GVM-SI with these parameters (``apply=False``: compute only)."""

    return lambda env: GVM(env, SafetyIndex(params, geometry=geometry), threshold=threshold,
                           method="GVM-SI", apply=apply)


def avm(apply: bool = True, geometry: str = "surface") -> Wrap:
    """A wrapper factory for M-4 with the dissertation's AVM parameters."""

    return lambda env: AVM(env, apply=apply, geometry=geometry)


def speed_profile(wrap: Wrap, variant: str = "approach", seed: int = 0,
                  max_seconds: float = 8.0, env_id: str | None = None) -> SpeedProfile:
    """One episode of TC-5 (``env_id``, :data:`FAIR_ENV` by default; ``variant``) under ``wrap``
    driven by the trajectory policy, cut at ``max_seconds`` of simulated time."""

    env = wrap(gym.make(env_id or FAIR_ENV, variant=variant, max_episode_seconds=max_seconds))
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


def with_case_ii(params: SIParams, beta: float, width: float,
                 max_human_accel: float | None = None) -> SIParams:
    """``params`` with case (ii)'s beta (1/(N s)) and Gaussian width (m) replaced, and A_h
    (m/s^2) when given."""
    params = replace(params, case_ii=replace(params.case_ii, beta=beta, width=width))
    return params if max_human_accel is None else replace(params,
                                                          max_human_accel=max_human_accel)


class _BudgetExhaustedError(Exception):
    """The evaluation budget of :func:`calibrate_fair` is spent."""


def calibrate_fair(evaluations: int = 150, start: SIParams | None = None,
                   threshold: float = DEFAULT_THRESHOLD, seed: int = 0,
                   log: Callable[[str], None] | None = None, geometry: str = "surface",
                   fit_accel: bool = True,
                   accel_range: tuple[float, float] = HUMAN_ACCEL_RANGE) -> FairFit:
    """Fit case (ii)'s beta and width, and A_h, so GVM-SI's speed profile on the approach
    matches M-4's (both with the distances of ``geometry``).

    A log-spaced grid over :data:`BETA_RANGE` x :data:`WIDTH_RANGE` (x ``accel_range``) of about
    half the budget is followed by Nelder-Mead (scipy, bounded to the ranges) in log space from
    the best point so far. The starting parameters are evaluated first and the best evaluated
    point is returned, so the fit is never worse than ``start`` on the objective
    (:func:`profile_error`); every evaluated candidate is in :attr:`FairFit.trials`.

    Args:
        evaluations: episodes to spend (>= 1), each ~4 s simulated.
        start: the starting parameters (the Fig. 4.3/4.4 preset when None; its A_h is clipped
            into ``accel_range`` when A_h is fitted).
        threshold: zeta_SI (kept fixed).
        seed: the episodes' seed.
        log: called with a line per evaluation (None: silent).
        geometry: the shared distance definition of both methods ("surface" or "axis").
        fit_accel: fit A_h as well (else keep ``start``'s).
        accel_range: bounds of A_h (m/s^2), within :data:`HUMAN_ACCEL_RANGE` by default.
    """
    from scipy.optimize import minimize

    if evaluations < 1:
        raise ParameterError(f"evaluations must be >= 1, got {evaluations}")
    lo, hi = (float(a) for a in accel_range)
    if not 0.0 < lo <= hi:
        raise ParameterError(f"accel_range must be 0 < low <= high (m/s^2), got {accel_range}")
    start = SIParams.figure_4_3() if start is None else start
    if fit_accel:
        start = replace(start, max_human_accel=min(max(start.max_human_accel, lo), hi))
    reference = speed_profile(avm(geometry=geometry), seed=seed)
    horizon = float(reference.time[-1]) + 1e-9     # GVM-SI episodes are cut where M-4 finished
    best: dict[str, object] = {}
    trials: dict[tuple[float, ...], float] = {}

    def objective(x: np.ndarray) -> float:
        key = tuple(round(float(v), 6) for v in x)
        if key in trials:
            return trials[key]
        if len(trials) >= evaluations:
            raise _BudgetExhaustedError
        accel = math.exp(key[2]) if fit_accel else None
        params = with_case_ii(start, math.exp(key[0]), math.exp(key[1]), accel)
        profile = speed_profile(gvm_si(params, threshold, geometry=geometry), seed=seed,
                                max_seconds=horizon)
        trials[key] = error = profile_error(profile, reference)
        if not best or error < best["error"]:
            best.update(error=error, params=params, profile=profile, x=np.array(key))
        if log is not None:
            log(f"[{len(trials):3d}/{evaluations}] beta {math.exp(key[0]):7.3f} "
                f"width {math.exp(key[1]):6.3f} m A_h {params.max_human_accel:6.3f} m/s^2 "
                f"-> RMS {error:.4f} m/s")
        return error

    ranges = [BETA_RANGE, WIDTH_RANGE] + ([(lo, hi)] if fit_accel else [])
    x0 = np.log([start.case_ii.beta, start.case_ii.width]
                + ([start.max_human_accel] if fit_accel else []))
    n_grid = max(1, int(((evaluations - 1) / 2) ** (1.0 / len(ranges))))
    axes = [np.linspace(*np.log(r), n_grid + 2)[1:-1] if r[0] < r[1] else np.log([r[0]])
            for r in ranges]
    try:
        objective(x0)
        error_before, start_profile = best["error"], best["profile"]
        for point in np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(ranges)):
            objective(point)
        x = best["x"]
        minimize(objective, x, method="Nelder-Mead", bounds=np.log(ranges),
                 options={"initial_simplex": np.vstack([x, x + 0.2 * np.eye(len(x))]),
                          "xatol": 0.01, "fatol": 1e-4, "maxfev": evaluations})
    except _BudgetExhaustedError:
        pass
    rows = tuple(sorted(((math.exp(k[0]), math.exp(k[1]),
                          math.exp(k[2]) if fit_accel else start.max_human_accel, e)
                         for k, e in trials.items()), key=lambda r: r[3]))
    return FairFit(best["params"], threshold, error_before, best["error"], len(trials),
                   reference, start_profile, best["profile"], geometry, rows)


def save_si_params(path: str | Path, params: SIParams, threshold: float,
                   geometry: str = "surface", **record: object) -> Path:
    """Write SI parameters, zeta_SI and the geometry they are for as JSON (distances m, speeds
    m/s, accelerations m/s^2, masses kg); ``record`` adds fields (the fit's command, result and
    candidates)."""
    unknown = sorted(set(record) - set(RECORD_KEYS))
    if unknown:
        raise ParameterError(f"record keys {unknown} are not part of a GVM-SI parameter file; "
                             f"accepted: {', '.join(RECORD_KEYS)}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"threshold": threshold, "geometry": geometry, "si_params": asdict(params), **record}
    path.write_text(json.dumps(data, indent=2) + "\n")
    return path


FILE_KEYS = ("threshold", "si_params", "geometry")
"""Keys of a GVM-SI parameter file that are read: zeta_SI and the parameters (both required) and
the geometry (default "surface")."""
RECORD_KEYS = ("command", "fitted", "accel_range", "result", "candidates")
"""Further keys of a GVM-SI parameter file: what ``calibrate-fair`` records about the fit (not
read back)."""
SI_KEYS = tuple(f.name for f in fields(SIParams))
"""Keys of a file's ``si_params`` (each optional: :class:`~hri_safety_gym.safety.SIParams`'s
default)."""
CASE_KEYS = tuple(f.name for f in fields(DSCase))
"""Keys of ``si_params.case_ii`` and ``si_params.case_iii`` (``beta`` required)."""


def _read_json(path: Path) -> object:
    """The JSON in ``path``; a ParameterError naming the file and the JSON error."""
    try:
        return json.loads(path.read_text())
    except OSError as err:
        raise ParameterError(f"{path}: cannot read the GVM-SI parameter file ({err})") from None
    except UnicodeDecodeError as err:
        raise ParameterError(f"{path}: not a GVM-SI parameter file (not text: {err})") from None
    except json.JSONDecodeError as err:
        raise ParameterError(f"{path}: not valid JSON ({err.msg} at line {err.lineno} column "
                             f"{err.colno})") from None


def _check_keys(path: Path, where: str, value: object, accepted: tuple[str, ...],
                required: tuple[str, ...] = ()) -> dict:
    """``value`` as a dict whose keys are among ``accepted`` and include ``required``; else a
    ParameterError naming the file, the key (``where``: its place in the file) and the
    accepted keys."""
    name = f"{where} " if where else ""
    listed = ", ".join(accepted)
    if not isinstance(value, dict):
        raise ParameterError(f"{path}: {name or 'the file '}must be a JSON object with the keys "
                             f"{listed}, got {type(value).__name__}")
    prefix = f"{where}." if where else ""
    for key in value:
        if key not in accepted:
            raise ParameterError(f"{path}: unknown key {prefix}{key!s}; accepted keys of "
                                 f"{name or 'the file '}are {listed}")
    for key in required:
        if key not in value:
            raise ParameterError(f"{path}: missing key {prefix}{key}; {name or 'the file '}"
                                 f"needs {', '.join(required)} (accepted: {listed})")
    return value


def load_si_fit(path: str | Path) -> tuple[SIParams, float, str]:
    """(SI parameters, zeta_SI, geometry) from a :func:`save_si_params` file (geometry
    "surface" when the file does not say). Its keys are :data:`FILE_KEYS` and
    :data:`RECORD_KEYS`, ``si_params``'s are :data:`SI_KEYS`, each case's :data:`CASE_KEYS`.

    Raises:
        ParameterError: naming the file and the JSON error, an unknown or missing key (with
            the accepted ones) or an invalid value.
    """
    path = Path(path)
    data = _check_keys(path, "", _read_json(path), FILE_KEYS + RECORD_KEYS,
                       required=("threshold", "si_params"))
    _check_numbers(path, "", data, {"threshold": float})
    values = dict(_check_keys(path, "si_params", data["si_params"], SI_KEYS))
    _check_numbers(path, "si_params", values, _number_fields(SIParams))
    for case in ("case_ii", "case_iii"):
        if case in values:
            where = f"si_params.{case}"
            entries = _check_keys(path, where, values[case], CASE_KEYS, required=("beta",))
            _check_numbers(path, where, entries, _number_fields(DSCase))
            values[case] = _valid(path, where, lambda e=entries: DSCase(**e))
    params = _valid(path, "si_params", lambda: SIParams(**values))
    threshold = _valid(path, "", lambda: check_range("threshold", data["threshold"],
                                                     -params.ds_max, 0.0))
    geometry = _valid(path, "", lambda: check_choice("geometry", data.get("geometry", "surface"),
                                                     GEOMETRIES))
    return params, threshold, geometry


def _valid(path: Path, where: str, make: Callable[[], object]):
    """``make()``; its ParameterError (or UnknownNameError) as a ParameterError naming the file
    and the place in it (``where``)."""
    try:
        return make()
    except (ParameterError, UnknownNameError) as err:
        raise ParameterError(f"{path}: {where + ': ' if where else ''}{err}") from None


def _number_fields(kind: type) -> dict[str, type]:
    """The fields of the dataclass ``kind`` annotated ``float`` or ``int``, with that type."""
    types = {"float": float, "int": int}
    return {f.name: types[f.type] for f in fields(kind) if f.type in types}


def _check_numbers(path: Path, where: str, values: dict, numbers: dict[str, type]) -> None:
    """Raise a ParameterError naming the file and the key when a value of ``values`` named in
    ``numbers`` is not a JSON number of its type (an integer for ``int``; never a bool)."""
    prefix = f"{where}." if where else ""
    for name, kind in numbers.items():
        value = values.get(name, 0)
        if isinstance(value, bool) or not isinstance(value, int if kind is int else int | float):
            raise ParameterError(f"{path}: {prefix}{name} must be "
                                 f"{'an integer' if kind is int else 'a number'}, got {value!r}")


def load_si_params(path: str | Path) -> tuple[SIParams, float]:
    """(SI parameters, zeta_SI) from a :func:`save_si_params` file.

    Raises:
        ParameterError: a file that is not such JSON (or has invalid values).
    """
    params, threshold, _ = load_si_fit(path)
    return params, threshold


def add_calibrate_fair_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The options of ``calibrate-fair``: ``--out FILE``, ``--evaluations N``, ``--seed S``,
    ``--geometry``, ``--fixed-accel A``, ``--accel-range LOW HIGH``."""
    parser.add_argument("--out", default="si_params_fair.json",
                        help="where to write the fitted parameters (JSON; evaluate "
                             "--si-params; default %(default)s)")
    parser.add_argument("--evaluations", type=int, default=150,
                        help="episodes to spend on the fit (each ~4 s simulated; default "
                             "%(default)s)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the episodes (default %(default)s)")
    parser.add_argument("--geometry", choices=GEOMETRIES, default="surface",
                        help="the distance definition both methods use (default: surface)")
    parser.add_argument("--fixed-accel", type=float, default=None, metavar="A",
                        help="keep A_h at A m/s^2 instead of fitting it (default: fitted)")
    parser.add_argument("--accel-range", type=float, nargs=2, default=HUMAN_ACCEL_RANGE,
                        metavar=("LOW", "HIGH"),
                        help="bounds of the fitted A_h in m/s^2 (default: %(default)s, peak "
                             "hand accelerations of human reaches)")
    return parser


def run_calibrate_fair(args: argparse.Namespace) -> int:
    """``calibrate-fair``: fit, print the parameters, the profile errors and the restriction
    onsets (approach and TC-5), write ``args.out`` with the command, the result and every
    candidate evaluated."""
    import sys

    fixed = getattr(args, "fixed_accel", None)
    geometry = getattr(args, "geometry", "surface")
    start = SIParams.figure_4_3() if fixed is None else replace(SIParams.figure_4_3(),
                                                                 max_human_accel=fixed)
    fit = calibrate_fair(args.evaluations, start=start, seed=args.seed, log=print,
                         geometry=geometry, fit_accel=fixed is None,
                         accel_range=tuple(getattr(args, "accel_range", HUMAN_ACCEL_RANGE)))
    case = fit.params.case_ii
    print(f"case (ii): beta {case.beta:.4f} 1/(N s), width C {case.width:.4f} m "
          f"(A {case.height}, B {case.center} m); A_h {fit.params.max_human_accel:.4f} m/s^2; "
          f"threshold {fit.threshold}; geometry {geometry}")
    print(f"profile error (RMS speed difference to M-4): {fit.error_before:.4f} m/s before, "
          f"{fit.error_after:.4f} m/s after ({fit.evaluations} episodes)")
    onsets = {}
    tc5 = {name: speed_profile(wrap, variant="standard", seed=args.seed, env_id=FAIR_ENV)
           for name, wrap in (("M-4", avm(geometry=geometry)),
                              ("GVM-SI", gvm_si(fit.params, fit.threshold, geometry=geometry)))}
    for label, profiles in (("approach", {"M-4": fit.reference, "GVM-SI": fit.fitted}),
                            (FAIR_ENV.split("/")[1], tc5)):
        onsets[label] = {name: list(p.onset) for name, p in profiles.items()}
        text = ", ".join(f"{name} {p.onset[0]:.2f} s at {p.onset[1]:.3f} m"
                         for name, p in profiles.items())
        print(f"restriction onset on {label}: {text}")
    command = "hri-safety-gym calibrate-fair " + " ".join(sys.argv[2:]) if len(sys.argv) > 1 \
        else "calibrate_fair()"
    record = {
        "command": command,
        "fitted": ["case_ii.beta", "case_ii.width"] + (["max_human_accel"] if fixed is None
                                                        else []),
        "accel_range": list(getattr(args, "accel_range", HUMAN_ACCEL_RANGE)),
        "result": {"error_before": fit.error_before, "error_after": fit.error_after,
                   "evaluations": fit.evaluations, "reference": "M-4 on " + FAIR_ENV
                   + " variant='approach'", "onsets": onsets},
        "candidates": [dict(zip(("beta", "width", "max_human_accel", "rms_error"), row,
                                strict=True)) for row in fit.trials],
    }
    print(f"wrote {save_si_params(args.out, fit.params, fit.threshold, geometry, **record)}")
    return 0
