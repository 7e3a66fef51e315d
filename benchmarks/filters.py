"""Time per ``scale`` call, fast library against the literal twins (tests/reference), for M-3,
M-4 and GVM-SI on 16 robot points x 23 human segments, and the WHA closed-form error.

Run: ``python benchmarks/filters.py [--states N] [--wha N]``. Prints figures only (never run by
pytest). States are instants of approach motions (tests/reference/states.approach_state).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hri_safety_gym.safety import AVMFilter, GVMFilter, SafetyIndex, SIParams, safety_index
from tests.reference import literal_avm as la
from tests.reference import literal_gvm as lg
from tests.reference import literal_si as ls
from tests.reference.states import approach_state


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--states", type=int, default=2000, help="states for the fast timings")
    parser.add_argument("--literal", type=int, default=40, help="states for the literal ones")
    parser.add_argument("--wha", type=int, default=1000, help="states for the WHA error")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    cases = [approach_state(rng) for _ in range(args.states)]
    slow = cases[:args.literal]
    si = SafetyIndex()
    gvm = GVMFilter(si)
    hse = lg.hse_si(SIParams())
    rows = [
        ("M-3", lambda s, q: AVMFilter(points="closest").scale(s, q, 0.01),
         lambda s, q: la.avm(s, list(q), points="closest")),
        ("M-4", lambda s, q: AVMFilter().scale(s, q, 0.01), lambda s, q: la.avm(s, list(q))),
        ("GVM-SI", lambda s, q: gvm.scale(s, q, 0.01),
         lambda s, q: lg.gvm(s, list(q), hse, -0.8)),
    ]
    for _ in range(50):   # warm-up (caches, branch predictors)
        for _, fast, _ in rows:
            fast(*cases[0])
    print(f"16 robot points x 23 human segments, one core, numpy {np.__version__}")
    for name, fast, literal in rows:
        t_fast, t_lit = timings(fast, cases), timings(literal, slow)
        print(line(f"{name} fast", t_fast))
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

    params = SIParams()
    x_h = rng.uniform(-0.6, 0.6, (args.wha, 3))
    x_r = rng.uniform(-0.6, 0.6, (args.wha, 3))
    v_h = rng.normal(size=(args.wha, 3)) * rng.uniform(0, 1.5, (args.wha, 1)) / np.sqrt(3)
    v_r = rng.normal(size=(args.wha, 3)) * rng.uniform(0, 0.6, (args.wha, 1)) / np.sqrt(3)
    radius = rng.uniform(0.0, 0.1, args.wha)
    closed = -safety_index(x_h, v_h, x_r, v_r, params, radius)
    brute = np.array([ls.ds_brute_force(x_h[i], v_h[i], x_r[i], v_r[i], params, radius[i])
                      for i in range(args.wha)])
    error = np.abs(brute - closed)
    print(f"WHA closed form vs brute force (eq. 4.11), {args.wha} states: |DS error| "
          f"{error.mean():.4f} +- {error.std():.4f} (median {np.median(error):.4f}, "
          f"{np.mean(error > 0.1):.1%} of states above 0.1)")


if __name__ == "__main__":
    main()
