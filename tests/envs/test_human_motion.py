"""Tests of the human behaviours: stochastic ball task, replayed recordings, writers, factory."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np
import pytest

from hri_safety_gym.envs.human.factory import HUMAN_KINDS, make_motion
from hri_safety_gym.envs.human.motion import BallTaskMotion, HumanMotion, StaticPose
from hri_safety_gym.envs.human.replay import (
    ENDPOINT_COLUMNS,
    MOTIONS_DIR,
    MVN_BVH_NAMES,
    SHIPPED_BVH,
    SHIPPED_CSV,
    ReplayMotion,
    bvh_text,
    write_bvh,
    write_motion,
    write_shipped_motions,
)
from hri_safety_gym.envs.human.segments import SEGMENTS
from hri_safety_gym.envs.human.skeleton import JOINTS, skeleton_for
from hri_safety_gym.envs.human.stochastic import StochasticBallTaskMotion, StochasticHumanParams
from hri_safety_gym.envs.layouts import ROBOT_TARGETS, SETUPS
from hri_safety_gym.errors import MotionFileError, ParameterError, UnknownNameError

LAY = SETUPS[2]  # setup 3: the right arm faces the robot's targets
SK = skeleton_for()
RATE = 100.0


def _stochastic(**params: object) -> StochasticBallTaskMotion:
    return StochasticBallTaskMotion(LAY.human_root, LAY.human_yaw, LAY.boxes,
                                    arm=LAY.moving_arms[0],
                                    default_target=ROBOT_TARGETS.mean(axis=0), **params)


def _run(motion: HumanMotion, seconds: float, seed: int, targets: bool = True) -> np.ndarray:
    """Reset with ``seed`` and play ``seconds`` at 100 Hz like the env (observe, then query);
    the robot's target changes every 3 s. Returns the (n, 23, 2, 3) end points."""
    motion.reset(np.random.default_rng(seed))
    frames = []
    for k, t in enumerate(np.arange(0.0, seconds, 1.0 / RATE)):
        if targets:
            motion.observe(ROBOT_TARGETS[(k // 300) % len(ROBOT_TARGETS)], np.zeros(3))
        frames.append(motion.endpoints(t))
    return np.array(frames)


def _palm(frames: np.ndarray, side: str) -> np.ndarray:
    return SK.palm_position(frames, side)


# ---------------------------------------------------------------------- stochastic
def test_stochastic_seeded_determinism_and_seeds_differ() -> None:
    a, b = _stochastic(irruption_rate=6.0), _stochastic(irruption_rate=6.0)
    first = _run(a, 40.0, seed=3)
    np.testing.assert_array_equal(first, _run(b, 40.0, seed=3))
    np.testing.assert_array_equal(first, _run(a, 40.0, seed=3))  # a second episode, same seed
    assert [x.kind for x in a.actions] == [x.kind for x in b.actions]
    assert np.abs(first - _run(b, 40.0, seed=4)).max() > 0.05


def test_stochastic_box_order_and_timing() -> None:
    m = _stochastic(irruption_rate=0.0, pause_probability=0.0)
    _run(m, 120.0, seed=1, targets=False)
    moves = m.actions
    assert all(x.kind == "move" for x in moves)
    assert all(x.to != x.box for x in moves)
    assert all(b.box == a.to for a, b in itertools.pairwise(moves))
    steps = {(x.box, x.to) for x in moves}
    assert len(steps) == 6  # every ordered pair of boxes occurs: the order is random
    starts = np.array([x.start for x in moves])
    offsets = starts - np.round(starts)  # one move per 1 s beat, jittered
    assert 0.02 < np.std(offsets) < 0.08
    assert np.all(np.abs(offsets) <= 0.1 + 1e-9)
    durations = np.array([x.end - x.start for x in moves])
    assert durations.min() >= 0.6 and durations.max() <= 1.0 + 1e-9 and np.std(durations) > 0.05
    assert len(moves) == pytest.approx(120, abs=3)
    # the hand is at rest over the box between moves
    frames = _run(m, 20.0, seed=1, targets=False)
    for x in m.actions[:10]:
        k = int(np.ceil(x.end * RATE))
        np.testing.assert_allclose(_palm(frames[k], "right"), m.targets[x.to], atol=1e-6)


def test_stochastic_pauses_happen() -> None:
    m = _stochastic(irruption_rate=0.0, pause_probability=0.3, pause_duration=(1.5, 2.0))
    _run(m, 100.0, seed=2, targets=False)
    gaps = np.array([b.start - a.end for a, b in itertools.pairwise(m.actions)])
    assert np.sum(gaps > 1.4) >= 10  # about 30 % of the moves wait
    quiet = _stochastic(irruption_rate=0.0, pause_probability=0.0)
    _run(quiet, 100.0, seed=2, targets=False)
    gaps = [b.start - a.end for a, b in itertools.pairwise(quiet.actions)]
    assert max(gaps) < 0.6


def test_stochastic_hand_limits_over_long_episode() -> None:
    p = StochasticHumanParams()
    m = _stochastic(irruption_rate=8.0, move_duration=(0.2, 0.4), irruption_duration=(0.2, 0.3))
    frames = _run(m, 200.0, seed=5)
    palm = _palm(frames, "right")
    v = np.diff(palm, axis=0) * RATE
    a = np.diff(palm, 2, axis=0) * RATE**2
    speed, accel = np.linalg.norm(v, axis=1), np.linalg.norm(a, axis=1)
    assert speed.max() <= p.max_hand_speed * 1.03
    assert accel.max() <= p.max_hand_acceleration * 1.05
    assert speed.max() > 0.8 * p.max_hand_speed  # the short durations were lengthened to the limit
    assert sum(x.kind == "irruption" for x in m.actions) >= 10
    # all segments move smoothly too (no jump between actions)
    assert np.abs(np.diff(frames, axis=0)).max() * RATE < 3.0


def test_irruptions_rate_and_direction() -> None:
    m = _stochastic(irruption_rate=4.0)
    seconds = 600.0
    frames = _run(m, seconds, seed=11)
    irruptions = [x for x in m.actions if x.kind == "irruption"]
    expected = 4.0 * seconds / 60.0
    assert abs(len(irruptions) - expected) < 3.0 * np.sqrt(expected)
    p = m.params
    palm = _palm(frames, "right")
    for x in irruptions:
        k = int(x.start * RATE // 300) % len(ROBOT_TARGETS)  # the target observed at the start
        np.testing.assert_array_equal(x.target, ROBOT_TARGETS[k])
        home = m.targets[x.box]
        reach = x.point - home
        toward = x.target - home
        cos = reach @ toward / (np.linalg.norm(reach) * np.linalg.norm(toward))
        assert cos > 1.0 - 1e-9
        assert np.linalg.norm(reach) <= p.irruption_reach + 1e-9
        assert np.linalg.norm(x.target - x.point) >= p.irruption_margin - 1e-9
        window = palm[int(np.ceil(x.start * RATE)):int(x.end * RATE)]
        assert np.linalg.norm(window - x.point, axis=1).min() < 2e-3  # the hand gets there
        np.testing.assert_allclose(window[-1], home, atol=2e-3)  # and comes back


def test_irruption_uses_default_target_until_observed() -> None:
    m = _stochastic(irruption_rate=30.0)
    _run(m, 30.0, seed=0, targets=False)
    irruptions = [x for x in m.actions if x.kind == "irruption"]
    assert irruptions
    for x in irruptions:
        np.testing.assert_array_equal(x.target, ROBOT_TARGETS.mean(axis=0))


def test_stochastic_velocities_match_finite_differences() -> None:
    m = _stochastic(irruption_rate=10.0)
    m.reset(np.random.default_rng(8))
    h = 1e-5
    for t in np.linspace(0.05, 30.0, 157):
        fd = (m.endpoints(t + h) - m.endpoints(t - h)) / (2 * h)
        np.testing.assert_allclose(m.velocities(t), fd, atol=2e-4)


def test_stochastic_params_validation() -> None:
    with pytest.raises(ParameterError, match="move_duration"):
        StochasticHumanParams(move_duration=(1.0, 0.5))
    with pytest.raises(ParameterError, match="pause_probability"):
        StochasticHumanParams(pause_probability=1.5)
    with pytest.raises(ParameterError, match="irruption_rate"):
        _stochastic(irruption_rate=-1.0)
    with pytest.raises(UnknownNameError, match="irruption_hold"):
        _stochastic(irruption_holds=(0.1, 0.2))
    with pytest.raises(ParameterError, match="default_target"):
        StochasticBallTaskMotion(LAY.human_root, LAY.human_yaw, LAY.boxes,
                                 default_target=(0.0, 0.0))


# ---------------------------------------------------------------------- replay
def _scripted() -> BallTaskMotion:
    return BallTaskMotion(LAY.human_root, LAY.human_yaw, LAY.boxes, arms=LAY.moving_arms)


@pytest.mark.parametrize(("name", "kind", "atol"), [
    ("m.csv", "angles", 1e-7), ("m.csv", "endpoints", 1e-7), ("m.npz", "angles", 1e-12),
    ("m.npz", "endpoints", 1e-12), ("m.bvh", "angles", 1e-6)])
def test_replay_round_trip(tmp_path: Path, name: str, kind: str, atol: float) -> None:
    motion, rate = _scripted(), 50.0
    path = write_motion(tmp_path / name, motion, 2.0, rate, kind=kind)
    replay = ReplayMotion.from_file(path, root_position=LAY.human_root, root_yaw=LAY.human_yaw)
    assert replay.rate == rate and replay.n_frames == 100
    assert replay.duration == pytest.approx(99 / rate)
    for t in np.arange(100) / rate:
        np.testing.assert_allclose(replay.endpoints(t), motion.endpoints(t), atol=atol)
    # between frames the interpolation stays close to the original motion
    for t in np.arange(99) / rate + 0.5 / rate:
        np.testing.assert_allclose(replay.endpoints(t), motion.endpoints(t), atol=2e-3)


def test_replay_places_the_recording(tmp_path: Path) -> None:
    path = write_motion(tmp_path / "m.npz", _scripted(), 1.0, 50.0, kind="endpoints")
    original = ReplayMotion.from_file(path, root_position=LAY.human_root,
                                      root_yaw=LAY.human_yaw)
    moved = ReplayMotion.from_file(path, root_position=(1.0, 2.0, 0.0), root_yaw=0.3)
    turn = 0.3 - LAY.human_yaw
    c, s = np.cos(turn), np.sin(turn)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    for t in (0.0, 0.5):
        expected = (original.endpoints(t) - LAY.human_root) @ rot.T + [1.0, 2.0, 0.0]
        np.testing.assert_allclose(moved.endpoints(t), expected, atol=1e-12)


def test_replay_velocities_hold_and_loop(tmp_path: Path) -> None:
    path = write_motion(tmp_path / "m.csv", _scripted(), 1.0, 50.0)
    replay = ReplayMotion.from_file(path, root_position=LAY.human_root,
                                    root_yaw=LAY.human_yaw)
    h = 1e-6
    for t in np.linspace(0.011, 0.97, 41):
        fd = (replay.endpoints(t + h) - replay.endpoints(t - h)) / (2 * h)
        np.testing.assert_allclose(replay.velocities(t), fd, atol=1e-5)
    last = replay.endpoints(replay.duration)
    np.testing.assert_array_equal(replay.endpoints(replay.duration + 5.0), last)
    assert not replay.velocities(replay.duration + 0.1).any()
    # 1 s of the 4 s task: looped, the hand jumps back from its 1 s pose to its first one
    looped = ReplayMotion.from_file(path, root_position=LAY.human_root,
                                    root_yaw=LAY.human_yaw, loop=True, allow_superhuman=True)
    assert looped.superhuman and not replay.superhuman
    assert looped.duration == np.inf
    np.testing.assert_allclose(looped.endpoints(1.0 + 0.3), looped.endpoints(0.3), atol=1e-12)
    np.testing.assert_allclose(looped.endpoints(1.0), replay.endpoints(0.0), atol=1e-12)


def test_bvh_names_mvn_and_mapping(tmp_path: Path) -> None:
    motion = _scripted()
    ours = write_bvh(tmp_path / "ours.bvh", motion, 0.5, 50.0)
    text = ours.read_text()
    # rename to Xsens MVN's classic names (longest first, so RightUpperArm is not hit twice)
    renamed = text
    for segment in sorted(SEGMENTS, key=len, reverse=True):
        renamed = renamed.replace(f"JOINT {segment}\n", f"JOINT @{MVN_BVH_NAMES[segment]}\n")
    renamed = renamed.replace("ROOT Pelvis", "ROOT Hips").replace("@", "")
    mvn = tmp_path / "mvn.bvh"
    mvn.write_text(renamed)
    kw = {"root_position": LAY.human_root, "root_yaw": LAY.human_yaw}
    a, b = ReplayMotion.from_file(ours, **kw), ReplayMotion.from_file(mvn, **kw)
    for t in (0.0, 0.2, 0.4):
        np.testing.assert_allclose(b.endpoints(t), a.endpoints(t), atol=1e-12)
    custom = tmp_path / "custom.bvh"
    custom.write_text(text.replace("JOINT RightHand\n", "JOINT R_Hand\n"))
    with pytest.raises(MotionFileError, match=r"custom\.bvh.*RightHand"):
        ReplayMotion.from_file(custom, **kw)
    mapping = {s: s for s in SEGMENTS} | {"RightHand": "R_Hand"}
    c = ReplayMotion.from_file(custom, mapping=mapping, **kw)
    np.testing.assert_allclose(c.endpoints(0.2), a.endpoints(0.2), atol=1e-12)


def test_bvh_tpose_rest_is_followed(tmp_path: Path) -> None:
    """A BVH whose rest pose is a T-pose (arms and hands out sideways, as Xsens MVN exports)
    of the same motion gives the same capsules."""
    motion, rate = _scripted(), 50.0
    sk = motion.skeleton
    t = np.arange(25) / rate
    q = motion.poses(t)
    rot, origin = sk.frames(q, motion.root_position, motion.root_yaw)
    local = sk.local_rotations(q)
    local[:, 0] = rot[:, 0]
    tpose = np.repeat(np.eye(3)[None], len(SEGMENTS), axis=0)  # rest rotation of each segment
    for side, angle in (("Right", -np.pi / 2), ("Left", np.pi / 2)):
        c, s = np.cos(angle), np.sin(angle)
        for part in ("UpperArm", "ForeArm", "Hand"):
            tpose[SEGMENTS.index(side + part)] = [[1, 0, 0], [0, c, -s], [0, s, c]]
    parents = sk.dims.parents
    up = tpose[np.where(parents < 0, 0, parents)]
    offsets = np.einsum("sij,sj->si", up, sk.dims.joint_offsets)
    tips = np.einsum("sij,sj->si", tpose, sk.dims.capsule_axes[:, 1])
    path = tmp_path / "tpose.bvh"
    path.write_text(bvh_text(parents, offsets, tips, origin[:, 0],
                             up @ local @ np.swapaxes(tpose, -1, -2), 1.0 / rate))
    assert re.search(r"OFFSET -28\.170000 -?0\.000000 ", path.read_text())  # right arm out
    replay = ReplayMotion.from_file(path, root_position=LAY.human_root, root_yaw=LAY.human_yaw)
    for tk in t:
        np.testing.assert_allclose(replay.endpoints(tk), motion.endpoints(tk), atol=1e-6)


def test_shipped_files_are_small_and_reproducible(tmp_path: Path) -> None:
    lay = SETUPS[0]
    for name in (SHIPPED_CSV, SHIPPED_BVH):
        assert (MOTIONS_DIR / name).stat().st_size < 200_000
    fresh = write_shipped_motions(tmp_path)
    for path in fresh:
        assert path.read_text() == (MOTIONS_DIR / path.name).read_text()
    motion = BallTaskMotion(lay.human_root, lay.human_yaw, lay.boxes, arms=lay.moving_arms)
    replay = make_motion("replay", root_position=lay.human_root, root_yaw=lay.human_yaw,
                         motion_file=SHIPPED_CSV, loop=True)
    for t in np.arange(0.0, 8.0, 0.02):
        np.testing.assert_allclose(replay.endpoints(t), motion.endpoints(t), atol=1e-7)


def _csv(path: Path, header: list[str], rows: np.ndarray, rate: str | None = "50") -> Path:
    lines = ([f"# rate_hz = {rate}"] if rate else []) + [",".join(header)]
    lines += [",".join(f"{v:.6g}" for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def _bad_files(tmp: Path) -> list[tuple[Path, dict, str]]:
    angles = np.zeros((5, len(JOINTS)))
    ends = np.zeros((5, len(ENDPOINT_COLUMNS)))
    nan = angles.copy()
    nan[2, 3] = np.nan
    bvh = write_bvh(tmp / "good.bvh", _scripted(), 0.2, 50.0).read_text()
    (tmp / "truncated.bvh").write_text(bvh.rsplit("\n", 3)[0] + "\n")
    (tmp / "garbage.bvh").write_text("HIERARCHY\nnot a skeleton\n")
    np.savez(tmp / "shape.npz", endpoints=np.zeros((5, 23, 3)), rate=50.0)
    np.savez(tmp / "both.npz", angles=angles, endpoints=np.zeros((5, 23, 2, 3)))
    np.savez(tmp / "joints.npz", angles=angles, joints=np.array(["elbow", *JOINTS[1:]]),
             rate=50.0)
    (tmp / "broken.npz").write_bytes(b"not a zip")
    (tmp / "motion.txt").write_text("x")
    return [
        (_csv(tmp / "missing.csv", list(JOINTS[1:]), angles[:, 1:]), {}, "missing joint"),
        (_csv(tmp / "unknown.csv", [*JOINTS, "tail"], np.zeros((5, len(JOINTS) + 1))), {},
         "unknown joints.*tail"),
        (_csv(tmp / "ends.csv", list(ENDPOINT_COLUMNS[:-1]), ends[:, :-1]), {},
         "missing.*LeftToe_d_z"),
        (_csv(tmp / "nan.csv", list(JOINTS), nan), {}, "non-finite.*frame 2"),
        (_csv(tmp / "short.csv", list(JOINTS), angles[:1]), {}, "too few frames"),
        (_csv(tmp / "norate.csv", list(JOINTS), angles, rate=None), {}, "rate"),
        (_csv(tmp / "zerorate.csv", list(JOINTS), angles, rate="0"), {}, "rate must be"),
        (_csv(tmp / "ok.csv", list(JOINTS), angles), {"rate": -5.0}, "rate must be"),
        (tmp / "truncated.bvh", {}, "frames"),
        (tmp / "garbage.bvh", {}, "BVH"),
        (tmp / "shape.npz", {}, "shape"),
        (tmp / "both.npz", {}, "exactly one"),
        (tmp / "joints.npz", {}, "unknown joints.*elbow"),
        (tmp / "broken.npz", {}, "NPZ"),
        (tmp / "motion.txt", {}, "format"),
        (tmp / "absent.csv", {}, "no such file"),
    ]


def test_bad_files_raise_motion_file_error_naming_the_file(tmp_path: Path) -> None:
    for path, kwargs, what in _bad_files(tmp_path):
        with pytest.raises(MotionFileError, match=what) as info:
            ReplayMotion.from_file(path, **kwargs)
        assert path.name in str(info.value), str(info.value)


# ---------------------------------------------------------------------- factory, protocol
def test_factory_kinds_and_errors() -> None:
    kw = {"root_position": LAY.human_root, "root_yaw": LAY.human_yaw, "boxes": LAY.boxes,
          "arms": LAY.moving_arms}
    assert isinstance(make_motion("scripted", **kw), BallTaskMotion)
    stochastic = make_motion("stochastic", irruption_rate=1.0, **kw)
    assert isinstance(stochastic, StochasticBallTaskMotion)
    assert stochastic.params.irruption_rate == 1.0
    np.testing.assert_allclose(stochastic.default_target, ROBOT_TARGETS.mean(axis=0))
    replay = make_motion("replay", root_position=LAY.human_root, root_yaw=LAY.human_yaw,
                         motion_file=MOTIONS_DIR / SHIPPED_BVH)
    assert isinstance(replay, ReplayMotion) and replay.rate == 25.0
    with pytest.raises(UnknownNameError, match="scripted, stochastic, replay"):
        make_motion("random", **kw)
    with pytest.raises(ParameterError, match="motion_file"):
        make_motion("replay", **kw)
    with pytest.raises(ParameterError, match="motion_file"):
        make_motion("scripted", motion_file=SHIPPED_CSV, **kw)
    with pytest.raises(ParameterError, match="one arm"):
        make_motion("stochastic", **{**kw, "arms": ("right", "left")})
    assert HUMAN_KINDS == ("scripted", "stochastic", "replay", "none")


def test_every_motion_follows_the_protocol_and_observe() -> None:
    motions = [StaticPose(), _scripted(), _stochastic(),
               make_motion("replay", root_position=LAY.human_root, root_yaw=LAY.human_yaw,
                           motion_file=SHIPPED_CSV)]
    for motion in motions:
        assert isinstance(motion, HumanMotion)
        motion.reset(np.random.default_rng(0))
        before = motion.endpoints(0.5).copy()
        motion.observe(ROBOT_TARGETS[0], np.zeros(3))
        assert motion.endpoints(0.5).shape == (23, 2, 3)
        # C order, as the compiled kernels that read them are specialised for (a strided
        # array made every table lookup copy its rows: 2.7 against 1.2 us)
        assert motion.endpoints(0.5).flags.c_contiguous
        assert motion.velocities(0.5).flags.c_contiguous
        if not isinstance(motion, StochasticBallTaskMotion):
            np.testing.assert_array_equal(motion.endpoints(0.5), before)
