"""Time per ``scale`` call, fast library against the literal twins (tests/reference), for M-3,
M-4 and GVM-SI on 16 robot points x 23 human segments (with numba also the numpy path), and
the WHA closed-form error against brute force (eq. 4.11), per time sample and for the whole
Alg. 3, on the two ``point_states`` distributions.

Run: ``python benchmarks/filters.py [--states N] [--wha N]`` (``--wha 0`` skips the WHA figures).
Prints figures only (never run by pytest). Timing states are instants of approach motions
(tests/reference/states.approach_state). The filters are constructed once, as a controller
does.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hri_safety_gym import jit
from hri_safety_gym.safety import AVMFilter, GVMFilter, SafetyIndex, SIParams
from hri_safety_gym.safety.safety_index import SAMPLE_SELECTIONS
from tests.reference import literal_avm as la
from tests.reference import literal_gvm as lg
from tests.reference.literal_si import wha_errors
from tests.reference.states import POINT_DISTRIBUTIONS, approach_state, point_states


def timings(fn, cases) -> np.ndarray:
    """Seconds per call of fn(state, qdot) over the cases (each state used once)."""
    out = []
    for state, qdot in cases:
        start = time.perf_counter()
        fn(state, qdot)
        out.append(time.perf_counter() - start)
    return np.array(out)


def line(name: str, t: np.ndarray) -> str:
    return (f"{name:<22} median {np.median(t) * 1e6:9.1f} us   p99 "
            f"{np.percentile(t, 99) * 1e6:9.1f} us   (n={len(t)})")


def wha_report(n: int, preset: str = "fitted") -> None:
    """Mean +- std (median) of |DS brute force - DS closed form| over n states of each
    distribution of ``point_states``: (a) per time sample, (b) the whole Alg. 3, for both
    sample selections, with the SI parameters ``preset`` ("fitted": the defaults, the fair
    fit; "figure": ``SIParams.figure_4_3()``)."""
    base = SIParams() if preset == "fitted" else SIParams.figure_4_3()
    print(f"WHA error, SI parameters {preset} (A_h {base.max_human_accel:.3f} m/s^2)")
    for kind in POINT_DISTRIBUTIONS:
        x_h, v_h, x_r, v_r, radius = point_states(np.random.default_rng(0), n, kind)
        for selection in SAMPLE_SELECTIONS:
            params = replace(base, sample_selection=selection)
            per_sample, whole = wha_errors(x_h, v_h, x_r, v_r, params, radius)
            for label, error in (("(a) per sample", per_sample), ("(b) Alg. 3", whole)):
                e = np.abs(error)
                print(f"WHA {kind:<4} {selection:<12} {label:<15} |DS error| {e.mean():.4f} +- "
                      f"{e.std():.4f} (median {np.median(e):.4f}, {np.mean(e > 0.1):.1%} > 0.1)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--states", type=int, default=2000, help="states for the fast timings")
    parser.add_argument("--literal", type=int, default=40, help="states for the literal ones")
    parser.add_argument("--wha", type=int, default=1000, help="states for the WHA error")
    parser.add_argument("--wha-params", default="fitted,figure",
                        help="SI parameter presets of the WHA error (fitted, figure)")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    cases = [approach_state(rng) for _ in range(args.states)]
    if not cases:     # --states 0: the WHA figures only
        for preset in args.wha_params.split(","):
            wha_report(args.wha, preset)
        return
    slow = cases[:args.literal]
    m3, m4, gvm = AVMFilter(points="closest"), AVMFilter(), GVMFilter(SafetyIndex())
    hse = lg.hse_si(SIParams())
    rows = [
        ("M-3", lambda s, q: m3.scale(s, q, 0.01),
         lambda s, q: la.avm(s, list(q), points="closest")),
        ("M-4", lambda s, q: m4.scale(s, q, 0.01), lambda s, q: la.avm(s, list(q))),
        ("GVM-SI", lambda s, q: gvm.scale(s, q, 0.01),
         lambda s, q: lg.gvm(s, list(q), hse, -0.8)),
    ]
    for _ in range(50):   # warm-up (caches, branch predictors, numba compilation)
        for _, fast, _ in rows:
            fast(*cases[0])
    print(f"16 robot points x 23 human segments, one core, numpy {np.__version__}, "
          f"numba kernels {'on' if jit.ENABLED else 'off'}")
    for name, fast, literal in rows:
        t_fast, t_lit = timings(fast, cases), timings(literal, slow)
        print(line(f"{name} fast", t_fast))
        if jit.ENABLED:
            jit.ENABLED = False
            print(line(f"{name} fast, numpy path", timings(fast, cases)))
            jit.ENABLED = True
        print(line(f"{name} literal", t_lit))
        print(f"{name:<22} speedup (median) {np.median(t_lit) / np.median(t_fast):8.0f}x")
    scales = np.array([gvm.scale(s, q, 0.01).scale for s, q in cases])
    print(f"GVM-SI scalers on these states: s = 1 {np.mean(scales == 1):.0%}, 0 < s < 1 "
          f"{np.mean((scales > 0) & (scales < 1)):.0%}, s = 0 {np.mean(scales == 0):.0%}")
    for label, mask in (("s = 1", scales == 1), ("s < 1", scales < 1)):
        if mask.any():
            t = timings(lambda s, q: gvm.scale(s, q, 0.01),
                        [c for c, keep in zip(cases, mask, strict=True) if keep])
            print(line(f"GVM-SI fast, {label}", t))
    if args.wha:
        for preset in args.wha_params.split(","):
            wha_report(args.wha, preset)


if __name__ == "__main__":
    main()
