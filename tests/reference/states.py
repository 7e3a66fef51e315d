"""Random SafetyState generators shared by the tests and benchmarks/filters.py."""

from __future__ import annotations

import numpy as np

from hri_safety_gym.safety import BODY_REGIONS, SafetyState


def unit_vector(rng: np.random.Generator) -> np.ndarray:
    """A direction drawn uniformly on the sphere."""
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def closest_pair_fields(rng: np.random.Generator, robot_point: np.ndarray, distance: float,
                        k: int, normal: np.ndarray | None = None) -> dict[str, object]:
    """SafetyState keywords of a closest pair at ``robot_point`` (m) with signed ``distance``
    (m, negative: penetration) along ``normal`` (random when None) and a random Jacobian; the
    human witness point is ``robot_point + distance * normal``, as MuJoCo reports it."""
    normal = unit_vector(rng) if normal is None else normal
    return {"closest_robot_point": robot_point,
            "closest_human_point": robot_point + distance * normal,
            "closest_jacobian": rng.normal(scale=0.3, size=(3, k)),
            "closest_distance": float(distance), "closest_normal": normal}


def random_state(rng: np.random.Generator, m: int, n: int, k: int = 4, *, spread: float = 0.6,
                 closest_pair: bool | None = None, robot_radii: bool | None = None,
                 human_speed: float = 1.0, names: bool = True) -> SafetyState:
    """A state with m robot points and n human capsules scattered in a cube of side ``spread``
    (m), random Jacobians (m/rad), end-point velocities up to ``human_speed`` m/s; the optional
    parts are drawn at random when None."""
    if closest_pair is None:
        closest_pair = bool(rng.random() < 0.5)
    if robot_radii is None:
        robot_radii = bool(rng.random() < 0.5)
    points = rng.uniform(-spread / 2, spread / 2, (m, 3))
    centers = rng.uniform(-spread / 2, spread / 2, (n, 1, 3))
    half = rng.normal(size=(n, 1, 3)) * rng.uniform(0.0, 0.2, (n, 1, 1))
    segments = np.concatenate([centers - half, centers + half], axis=1)
    kwargs = {}
    if closest_pair:
        kwargs = closest_pair_fields(rng, rng.uniform(-spread / 2, spread / 2, 3),
                                     rng.uniform(-0.05, spread / 2), k)
    if names:
        kwargs |= {"robot_point_names": tuple(f"r{j}" for j in range(m)),
                   "human_segment_names": tuple(f"h{h}" for h in range(n)),
                   "human_regions": tuple(rng.choice(BODY_REGIONS, n))}
    return SafetyState(
        robot_points=points, robot_jacobians=rng.normal(scale=0.3, size=(m, 3, k)),
        human_segments=segments, human_radii=rng.uniform(0.0, 0.06, n),
        human_velocities=rng.uniform(-1, 1, (n, 2, 3)) * human_speed / np.sqrt(3),
        robot_radii=rng.uniform(0.0, 0.05, m) if robot_radii else None, **kwargs)


def approach_state(rng: np.random.Generator, m: int = 16, n: int = 23, k: int = 16,
                   ) -> tuple[SafetyState, np.ndarray]:
    """One instant, uniform in time, of an approach motion: a robot body of m points (a 0.6 m
    arm) faces a human of n capsules (a 1.7 m body) whose hand reaches a random 0.05-1.5 m
    toward the robot's end-effector along a minimum-jerk profile (1 s, slower for long reaches
    so the peak stays <= 1.5 m/s; ending 0.05 m from it), while the command drives the
    end-effector toward the hand at up to about 0.3 m/s.
    Returns (state, qdot)."""
    robot = np.column_stack([np.linspace(0.0, 0.6, m), np.zeros(m),
                             1.1 + 0.15 * np.sin(np.linspace(0, np.pi, m))])
    tau = rng.uniform()
    reach = rng.uniform(0.05, 1.5)
    duration = max(1.0, 1.875 * reach / 1.5)
    gap = 0.05 + reach * (1.0 - (10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5))
    hand_speed = reach / duration * (30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4)
    base = np.array([0.6 + gap + 0.45, 0.0, 0.0])
    heights = np.linspace(0.05, 1.65, n)
    a = base + np.column_stack([rng.uniform(-0.1, 0.1, n), rng.uniform(-0.2, 0.2, n), heights])
    b = a + rng.normal(scale=0.08, size=(n, 3))
    hand = robot[-1] + np.array([gap, rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)])
    a[-1], b[-1] = hand, hand + np.array([0.08, 0.0, 0.0])
    segments = np.stack([a, b], axis=1)
    velocities = rng.normal(scale=0.05, size=(n, 2, 3))
    velocities[-1] = np.array([-hand_speed, 0.0, 0.0])
    jac = rng.normal(scale=0.05, size=(m, 3, k))
    jac[:, 0, 0] = np.linspace(0.1, 1.0, m)             # joint 0 drives points along +x
    qdot = rng.normal(scale=0.1, size=k)
    qdot[0] = rng.uniform(0.0, 0.3)
    gap_vector = (hand - [0.05, 0, 0]) - (robot[-1] + [0.04, 0, 0])
    state = SafetyState(
        robot_points=robot, robot_jacobians=jac, human_segments=segments,
        human_radii=np.full(n, 0.05), human_velocities=velocities,
        robot_radii=np.full(m, 0.04), closest_robot_point=robot[-1] + [0.04, 0, 0],
        closest_human_point=hand - [0.05, 0, 0], closest_jacobian=jac[-1],
        closest_distance=float(np.linalg.norm(gap_vector)),
        closest_normal=gap_vector / np.linalg.norm(gap_vector),
        robot_point_names=tuple(f"r{j}" for j in range(m)),
        human_segment_names=tuple(f"h{h}" for h in range(n)),
        human_regions=tuple(BODY_REGIONS[i % len(BODY_REGIONS)] for i in range(n)))
    return state, qdot


POINT_DISTRIBUTIONS = ("cube", "near")
"""Distributions of :func:`point_states` (see its docstring)."""


def point_states(rng: np.random.Generator, n: int, kind: str = "cube", spread: float = 1.2
                 ) -> tuple[np.ndarray, ...]:
    """n random (human point, robot point) states for the SI: ``(x_h, v_h, x_r, v_r, radius)``,
    (n, 3) arrays in m and m/s and (n,) radii in m.

    ``"cube"``: both points uniform in a cube of side ``spread`` (m); velocities of uniformly
    random direction (isotropic normal) with norms about U(0, 1.5) m/s (human) and U(0, 0.6) m/s
    (robot) (the normal's norm over sqrt(3) times the uniform); radii U(0, 0.1) m.
    ``"near"`` (the dissertation's situations: a hand near the end-effector): the robot point at
    the origin, the human point at a uniform direction and a distance U(0.05, 0.6) m, speeds
    U(0, 1.5) m/s (human) and U(0, 0.5) m/s (robot) in uniform directions, radii 0 (points).
    """
    if kind == "cube":
        x_h = rng.uniform(-spread / 2, spread / 2, (n, 3))
        x_r = rng.uniform(-spread / 2, spread / 2, (n, 3))
        v_h = rng.normal(size=(n, 3)) * rng.uniform(0, 1.5, (n, 1)) / np.sqrt(3)
        v_r = rng.normal(size=(n, 3)) * rng.uniform(0, 0.6, (n, 1)) / np.sqrt(3)
        return x_h, v_h, x_r, v_r, rng.uniform(0.0, 0.1, n)
    if kind != "near":
        raise ValueError(f"kind must be one of {POINT_DISTRIBUTIONS}, got {kind!r}")

    def directions() -> np.ndarray:
        d = rng.normal(size=(n, 3))
        return d / np.linalg.norm(d, axis=1, keepdims=True)
    x_h = directions() * rng.uniform(0.05, 0.6, (n, 1))
    v_h = directions() * rng.uniform(0.0, 1.5, (n, 1))
    v_r = directions() * rng.uniform(0.0, 0.5, (n, 1))
    return x_h, v_h, np.zeros((n, 3)), v_r, np.zeros(n)
