"""MuJoCo's C functions called from compiled loops, and numpy views of ``mjData``'s contacts.

A control step calls MuJoCo a dozen times: the substeps near the human one by one, the
kinematics and the collision passes of the measurement. Through the Python bindings each call
converts its arguments, and each read of ``data.contact`` builds a new ``MjContactList`` and new
arrays (about 1 us apiece). Here the same C functions (``mj_step``, ``mj_kinematics``,
``mj_collision`` of the ``libmujoco`` the bindings loaded) are called from numba-compiled loops
on the same ``mjModel``/``mjData`` (their ``_address``), through their addresses (a numba
intrinsic makes the indirect call, so the loops are cached on disk like the other kernels), and
the contacts are read through numpy views laid once over ``mjData``'s contact array. The
arithmetic on the contacts is the env's own kernel
(:func:`~hri_safety_gym.envs.kernels.closest_contact`), so the results are MuJoCo's and the
env's, bit for bit (``tests/envs/test_mujoco_c.py`` runs episodes both ways). Without numba
the same loops run as Python, calling the functions through ctypes.

No struct layout is written down here. :func:`probe_layout` finds it on the live data: the
contact fields' offsets and stride from the bindings' own contact arrays, the offset of
``ncon`` in ``mjData`` as the one int that follows ``data.ncon`` over three collision passes, and
the fields that hold the contact array's address as the pointers equal to it. Every compiled
call checks that those pointers still hold that address and that ``ncon`` fits the views; when
a check fails (or the probe found no unique layout) the caller runs its plain-Python path.

The compiled calls share the order of their arguments: MuJoCo's functions, the model and data
addresses and the contact views (``ncon``, the pointers, their slots, the base address, the
distances) first, then what the call needs that is fixed for a simulation, and last what
changes from call to call. ``Simulation`` binds all but the last once
(``functools.partial``), so a call passes only those.

A MuJoCo error (``mju_error``, e.g. an exhausted arena) inside these loops cannot become a
Python exception: the bindings' error handler throws through compiled frames, which ends the
process. MuJoCo raises errors only for broken models or memory exhaustion, which the env's
fixed scenes with a 13 MB arena do not reach; warnings are unaffected.
"""

from __future__ import annotations

import ctypes
import glob
import os
from dataclasses import dataclass
from typing import Any, NamedTuple

import mujoco
import numpy as np

from hri_safety_gym.envs.human.kernels import capsule_poses
from hri_safety_gym.envs.kernels import closest_contact
from hri_safety_gym.jit import ENABLED, jit

if ENABLED:
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic


def _load_library() -> ctypes.CDLL:
    """The ``libmujoco`` shared library next to the bindings (the one they are linked to)."""
    folder = os.path.dirname(mujoco.__file__)
    names = sorted(glob.glob(os.path.join(folder, "libmujoco.so*"))
                   + glob.glob(os.path.join(folder, "libmujoco*.dylib"))
                   + glob.glob(os.path.join(folder, "mujoco.dll")))
    if not names:
        raise OSError(f"no libmujoco shared library in {folder}")
    return ctypes.CDLL(names[0])


def _model_data_function(library: ctypes.CDLL, name: str) -> Any:
    """``void name(const mjModel*, mjData*)`` with both pointers passed as addresses."""
    function = getattr(library, name)
    function.argtypes = (ctypes.c_size_t, ctypes.c_size_t)
    function.restype = None
    return function


_LIBRARY = _load_library()
_C_FUNCTIONS = tuple(_model_data_function(_LIBRARY, name)
                     for name in ("mj_step", "mj_kinematics", "mj_collision"))
MJ_STEP, MJ_KINEMATICS, MJ_COLLISION = 0, 1, 2
"""Indices of MuJoCo's functions in :data:`FUNCTIONS`."""

if ENABLED:
    FUNCTIONS = np.array([ctypes.cast(f, ctypes.c_void_p).value for f in _C_FUNCTIONS],
                         dtype=np.uint64)
    """The addresses of ``mj_step``, ``mj_kinematics`` and ``mj_collision`` in this process
    (an argument of the compiled calls, not a constant in them, so they can be cached on
    disk); the ctypes functions themselves on the plain path."""

    @intrinsic
    def _call(typingctx: Any, address: Any, model: Any, data: Any) -> Any:
        """Call the C function ``void f(const mjModel*, mjData*)`` at ``address``."""
        if not all(isinstance(t, types.Integer) for t in (address, model, data)):
            return None

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            word = ir.IntType(64)
            function = ir.FunctionType(ir.VoidType(), [word, word])
            builder.call(builder.inttoptr(args[0], function.as_pointer()), [args[1], args[2]])
            return context.get_dummy_value()

        return types.void(address, model, data), codegen
else:
    FUNCTIONS = _C_FUNCTIONS

    def _call(address: Any, model: int, data: int) -> None:
        """Call the ctypes function ``address`` on the model and data addresses."""
        address(model, data)


_NCON_WINDOW = 256
"""Bytes before ``data.energy`` searched for ``ncon`` (the int sizes precede ``time``)."""
_POINTER_WINDOW = 128
"""Pointers after ``data.energy`` searched for the contact array's address (the buffers and the
arena-allocated arrays follow the info header)."""


@dataclass(frozen=True)
class ContactLayout:
    """Where ``mjData`` keeps its contacts, as found by :func:`probe_layout` (bytes).

    Attributes:
        ncon: offset of ``ncon`` from the start of ``mjData``.
        slots: offsets of the ``mjData`` fields that hold the contact array's address.
        stride: size of one ``mjContact``.
        fields: per field name, its offset in ``mjContact``, dtype, and inner shape and strides.
    """

    ncon: int
    slots: tuple[int, ...]
    stride: int
    fields: dict[str, tuple[int, np.dtype, tuple[int, ...], tuple[int, ...]]]


CONTACT_FIELDS = ("dist", "pos", "frame", "geom", "efc_address")
"""The contact fields the env reads (``data.contact.<name>``)."""


@dataclass(frozen=True, eq=False)
class RawContacts:
    """Views of one ``mjData``'s contact count and contact array (no copies).

    Attributes:
        ncon: (1,) int32 view of ``mjData.ncon``.
        pointers: uint64 view of the ``mjData`` words from the first to the last field
            holding the array's address.
        slots: (p,) indices of those fields in ``pointers``.
        base: that address.
        dist, pos, frame, geom, efc_address: strided views of the contact fields (as
            ``data.contact``'s), as long as the arena could hold; only ``[:ncon]`` is valid.
    """

    ncon: np.ndarray
    pointers: np.ndarray
    slots: np.ndarray
    base: np.uint64
    dist: np.ndarray
    pos: np.ndarray
    frame: np.ndarray
    geom: np.ndarray
    efc_address: np.ndarray


def _address(array: np.ndarray) -> int:
    return int(array.__array_interface__["data"][0])


def _view(address: int, nbytes: int, dtype: type) -> np.ndarray:
    """A numpy view of ``nbytes`` of raw memory at ``address``."""
    return np.frombuffer((ctypes.c_char * nbytes).from_address(address), dtype=dtype)


def probe_layout(model: mujoco.MjModel, geoms: np.ndarray, bodies: np.ndarray
                 ) -> ContactLayout | None:
    """Find where ``mjData`` keeps its contacts, on a scratch ``MjData`` of ``model``: three
    collision passes with the ``geoms``' gap and the ``bodies``' margin at 0, 0.5 and 100 m
    give three contact counts; ``ncon`` is the one int of the info header that follows them,
    the address fields those equal to the contact array's address. None when either is not
    found (then nothing here is used)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    start = _address(data.energy) - _NCON_WINDOW
    if start < data._address:
        return None
    header = _view(start, _NCON_WINDOW, np.int32)
    candidates = np.ones(header.size, dtype=bool)
    counts = set()
    saved = model.geom_gap[geoms].copy(), model.body_margin[bodies].copy()
    try:
        for reach in (0.0, 0.5, 100.0):
            model.geom_gap[geoms] = reach
            model.body_margin[bodies] = reach
            mujoco.mj_collision(model, data)
            candidates &= header == data.ncon
            counts.add(data.ncon)
    finally:
        model.geom_gap[geoms], model.body_margin[bodies] = saved
    (offsets,) = np.nonzero(candidates)
    if len(counts) < 2 or offsets.size != 1 or data.ncon < 2:
        return None
    contact = data.contact
    base = _address(contact.dist)
    pointers = _address(data.energy) + data.energy.nbytes
    (slots,) = np.nonzero(_view(pointers, 8 * _POINTER_WINDOW, np.uint64) == base)
    if slots.size == 0:
        return None
    fields = {name: (_address(getattr(contact, name)) - base, getattr(contact, name).dtype,
                     getattr(contact, name).shape[1:], getattr(contact, name).strides[1:])
              for name in CONTACT_FIELDS}
    layout = ContactLayout(start + 4 * int(offsets[0]) - data._address,
                           tuple(pointers + 8 * int(k) - data._address for k in slots),
                           contact.dist.strides[0], fields)
    views = contact_views(data, layout)
    if views is None or not all(np.array_equal(getattr(views, name)[:data.ncon],
                                               getattr(contact, name))
                                for name in CONTACT_FIELDS):
        return None
    return layout


def contact_views(data: mujoco.MjData, layout: ContactLayout) -> RawContacts | None:
    """Views of ``data``'s contacts laid out as ``layout`` (None when its address fields do not
    agree on one address). They stay valid while ``data`` lives; the compiled calls check
    them each time."""
    first = min(layout.slots)
    window = _view(data._address + first, max(layout.slots) - first + 8, np.uint64)
    slots = (np.array(layout.slots) - first) // 8
    base = int(window[slots[0]])
    if base == 0 or np.any(window[slots] != base):
        return None
    capacity = data.narena // layout.stride
    memory = (ctypes.c_char * (capacity * layout.stride)).from_address(base)
    views = {name: np.ndarray((capacity, *shape), dtype, memory, offset,
                              (layout.stride, *strides))
             for name, (offset, dtype, shape, strides) in layout.fields.items()}
    return RawContacts(_view(data._address + layout.ncon, 4, np.int32), window, slots,
                       np.uint64(base), **views)


@jit
def _valid(ncon: np.ndarray, pointers: np.ndarray, slots: np.ndarray, base: np.uint64,
           capacity: int) -> bool:
    """The views still describe the data: its contact array is where it was and fits them."""
    for k in slots:
        if pointers[k] != base:
            return False
    return ncon[0] <= capacity


@jit
def _collide(functions: np.ndarray, model: int, data: int, reach: float, gap: np.ndarray,
             margin: np.ndarray, geoms: np.ndarray, bodies: np.ndarray) -> None:
    """One collision pass with the human geoms' gap and bodies' margin at ``reach`` (m), both
    set back to 0 after it (see ``Simulation._collide``)."""
    for g in geoms:
        gap[g] = reach
    for b in bodies:
        margin[b] = reach
    _call(functions[MJ_COLLISION], model, data)
    for g in geoms:
        gap[g] = 0.0
    for b in bodies:
        margin[b] = 0.0


FOUND, NOT_FOUND, STALE_VIEWS = 1, 0, -1
"""What :func:`measure` returns: it wrote the closest pair; no pair was within reach; the
contact views are stale (nothing written)."""

PAIR_DISTANCE = 0
"""Where :func:`measure` writes the closest pair's signed surface distance (m) in its ``out``."""
PAIR_ROBOT_POINT, PAIR_HUMAN_POINT, PAIR_NORMAL = slice(1, 4), slice(4, 7), slice(7, 10)
"""Where :func:`measure` writes the closest pair's robot and human witness points (m) and the
unit normal (robot -> human) in its ``out``."""
PAIR_SIZE = 10
"""Length of :func:`measure`'s ``out`` (float)."""

IDS_ROBOT_GEOM, IDS_ROBOT_BODY, IDS_SEGMENT, IDS_SIZE = 0, 1, 2, 3
"""Where :func:`measure` writes the closest pair's ids in its ``out_ids`` (int64): the robot
geom, its body and the human segment; and the length of ``out_ids``."""


@jit
def measure(functions: np.ndarray, model: int, data: int, ncon: np.ndarray, pointers: np.ndarray,
            slots: np.ndarray, base: np.uint64, dist: np.ndarray, full_reach: float,
            gap: np.ndarray, margin: np.ndarray, geoms: np.ndarray, bodies: np.ndarray,
            pos: np.ndarray, frame: np.ndarray, geom: np.ndarray, is_robot_geom: np.ndarray,
            geom_body: np.ndarray, segment_of_geom: np.ndarray, out_ids: np.ndarray,
            reach: float, out: np.ndarray) -> int:
    """``Simulation.measure`` in one call: kinematics, the collision pass at ``reach`` (again at
    ``full_reach`` when it finds nothing) and the closest contact. Writes distance, robot point,
    human point and normal into ``out`` (:data:`PAIR_SIZE`,) and the robot geom, its body and
    the human segment (``geom_body``, ``segment_of_geom``) into ``out_ids`` (:data:`IDS_SIZE`,),
    at the places the ``PAIR_*`` and ``IDS_*`` constants name; returns
    :data:`FOUND`, :data:`NOT_FOUND` (no pair within reach) or :data:`STALE_VIEWS` (the views
    are stale: nothing written, the caller must measure itself)."""
    _call(functions[MJ_KINEMATICS], model, data)
    _collide(functions, model, data, reach, gap, margin, geoms, bodies)
    if ncon[0] == 0 and reach < full_reach:
        _collide(functions, model, data, full_reach, gap, margin, geoms, bodies)
    if not _valid(ncon, pointers, slots, base, dist.size):
        return STALE_VIEWS
    n = ncon[0]
    if n == 0:
        return NOT_FOUND
    distance, robot_point, human_point, normal, robot_geom, human_geom = closest_contact(
        dist[:n], pos[:n], frame[:n], geom[:n], is_robot_geom)
    out[PAIR_DISTANCE] = distance
    out[PAIR_ROBOT_POINT] = robot_point
    out[PAIR_HUMAN_POINT] = human_point
    out[PAIR_NORMAL] = normal
    out_ids[IDS_ROBOT_GEOM] = robot_geom
    out_ids[IDS_ROBOT_BODY] = geom_body[robot_geom]
    out_ids[IDS_SEGMENT] = segment_of_geom[human_geom]
    return FOUND


NO_CONTACT, CONTACT, STALE = 0, 1, 2
"""What :func:`substeps` stopped on: all substeps ran without an active contact; the last one
ended with one; the views went stale (the caller reads the contacts itself from then on)."""


class Substeps(NamedTuple):
    """What :func:`substeps` returns, by name (``Substeps(*substeps(...))``).

    Attributes:
        done: the substeps done so far (the index of the next one).
        status: :data:`NO_CONTACT`, :data:`CONTACT` or :data:`STALE`.
    """

    done: int
    status: int


class PlacedSteps(NamedTuple):
    """What :func:`place_step_and_measure` returns, by name
    (``PlacedSteps(*place_step_and_measure(...))``).

    Attributes:
        pos: (23, 3) the human's capsule positions (m).
        quat: (23, 4) their quaternions (wxyz).
        status: the physics steps' :data:`NO_CONTACT`, :data:`CONTACT` or :data:`STALE`.
        found: the measurement's result (:func:`measure`'s :data:`FOUND`, :data:`NOT_FOUND`
            or :data:`STALE_VIEWS`), :data:`NOT_MEASURED` when it did not run.
    """

    pos: np.ndarray
    quat: np.ndarray
    status: int
    found: int


@jit
def hold_targets(qpos: np.ndarray, qvel: np.ndarray, act: np.ndarray, ctrl: np.ndarray,
                 bias: np.ndarray, passive: np.ndarray, index: np.ndarray,
                 servo: np.ndarray) -> None:
    """The servos' anti-windup, after a physics step: each integrated position target ``act``
    is kept where its PD force ``F = kp (act - q) - kv qdot`` stays within what the servo may
    do. Beyond the force that holds the joint against gravity and velocity terms (MuJoCo's
    ``qfrc_bias`` less ``qfrc_passive``, which carries the bodies' gravity compensation), it
    may brake the joint's motion, and drive it toward the commanded velocity ``ctrl`` with at
    most ``kv (ctrl - qdot)`` (a velocity servo's push, up to ``tau``), but not catch up on
    position: so a deflected joint neither winds its target up nor springs back once the push
    ends (it resumes at its commanded velocity), and a stop holds the arm where it is.

    The brake is at most ``min(tau, max(rate, kv) |qdot|)``, ``rate`` the joint's armature
    over the physics timestep: the servo's damping ``kv qdot`` (integrated implicitly) cannot
    reverse the joint, and the armature is a lower bound of the joint's effective inertia, so
    a spring force of ``rate |qdot|`` cannot reverse it within one step either (a
    torque-limit brake at a small velocity would throw the joint back by up to
    tau h / armature, about 1 rad/s here). The target the
    next step acts on, ``act + h ctrl`` (the actuators act early), stays in the joint's range
    while the joint is (MuJoCo's own clamp of the target is off: this one replaces it); where a
    push has driven the joint beyond it, the
    window alone bounds the target (the servo holds and brakes there, and the joint limit, a
    constraint, brings the joint back: the servo does not pull it into the pusher).

    ``index`` (k, 4): each servo's qpos, dof, act and ctrl address; ``servo`` (k, 7): kp
    (N m/rad), kv (N m s/rad), tau (N m), target range low, high (rad), brake rate
    (N m s/rad), physics timestep h (s)."""
    for i in range(index.shape[0]):
        q, qd, a = qpos[index[i, 0]], qvel[index[i, 1]], index[i, 2]
        hold, command = bias[index[i, 1]] - passive[index[i, 1]], ctrl[index[i, 3]]
        kp, kv, tau = servo[i, 0], servo[i, 1], servo[i, 2]
        brake = min(tau, max(servo[i, 5], kv) * abs(qd))
        up = brake if qd < 0.0 else min(tau, kv * max(command - qd, 0.0))
        down = brake if qd > 0.0 else min(tau, kv * max(qd - command, 0.0))
        low = q + (kv * qd + hold - down) / kp
        high = q + (kv * qd + hold + up) / kp
        target = min(max(act[a], low), high)
        if servo[i, 3] <= q <= servo[i, 4]:
            ahead = servo[i, 6] * command
            target = min(max(target, servo[i, 3] - ahead), servo[i, 4] - ahead)
        act[a] = target


@jit
def record_servo_start(qvel: np.ndarray, bias: np.ndarray, passive: np.ndarray,
                       index: np.ndarray, start: np.ndarray) -> None:
    """Before a physics step: each servo's holding force (N m, ``qfrc_bias - qfrc_passive`` of
    the last forward pass: the one :func:`hold_targets` kept the target's window around) and
    its joint's velocity (rad/s) into ``start`` (k, 2), so that the step's actuator force can be
    judged against them after it (who drove the joint, ``Simulation.contact_report``)."""
    for i in range(index.shape[0]):
        dof = index[i, 1]
        start[i, 0] = bias[dof] - passive[dof]
        start[i, 1] = qvel[dof]


@jit
def _step(functions: np.ndarray, model: int, data: int, qpos: np.ndarray, qvel: np.ndarray,
          act: np.ndarray, ctrl: np.ndarray, bias: np.ndarray, passive: np.ndarray,
          servo_index: np.ndarray, servo: np.ndarray, servo_start: np.ndarray,
          hold: bool) -> None:
    """One physics step (after :func:`record_servo_start`), then the servos' anti-windup when
    ``hold`` (:func:`hold_targets`)."""
    record_servo_start(qvel, bias, passive, servo_index, servo_start)
    _call(functions[MJ_STEP], model, data)
    if hold:
        hold_targets(qpos, qvel, act, ctrl, bias, passive, servo_index, servo)


@jit
def substeps(functions: np.ndarray, model: int, data: int, ncon: np.ndarray,
             pointers: np.ndarray, slots: np.ndarray, base: np.uint64, dist: np.ndarray,
             mocap_pos: np.ndarray, mocap_quat: np.ndarray, rows: np.ndarray,
             efc_address: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, act: np.ndarray,
             ctrl: np.ndarray, bias: np.ndarray, passive: np.ndarray,
             servo_index: np.ndarray, servo: np.ndarray, servo_start: np.ndarray,
             hold: bool, first: int,
             pos: np.ndarray, quat: np.ndarray) -> tuple[int, int]:
    """Run physics substeps ``first``, ``first + 1``, ... each with the human's mocap bodies
    ``rows`` at that substep's pose (``pos`` (n, 23, 3), ``quat`` (n, 23, 4)), until one ends
    with an active contact (penetrating and in the solver, as ``Simulation.contact_report``
    reads them) or all n ran. Returns the fields of :class:`Substeps` (substeps done so far,
    :data:`NO_CONTACT`, :data:`CONTACT` or :data:`STALE`); stale views stop it before the next
    substep."""
    if not _valid(ncon, pointers, slots, base, dist.size):
        return first, STALE
    for i in range(first, pos.shape[0]):
        for s in range(rows.size):
            r = rows[s]
            for j in range(3):
                mocap_pos[r, j] = pos[i, s, j]
            for j in range(4):
                mocap_quat[r, j] = quat[i, s, j]
        _step(functions, model, data, qpos, qvel, act, ctrl, bias, passive, servo_index, servo,
              servo_start, hold)
        if not _valid(ncon, pointers, slots, base, dist.size):
            return i + 1, STALE
        if _active_contact(ncon, dist, efc_address):
            return i + 1, CONTACT
    return pos.shape[0], NO_CONTACT


@jit
def _active_contact(ncon: np.ndarray, dist: np.ndarray, efc_address: np.ndarray) -> bool:
    """Some contact penetrates and is in the solver (what ``Simulation.contact_report`` reads)."""
    for k in range(ncon[0]):  # noqa: SIM110 (a loop numba compiles)
        if dist[k] < 0 and efc_address[k] >= 0:
            return True
    return False


@jit
def place_and_step(functions: np.ndarray, model: int, data: int, ncon: np.ndarray,
                   pointers: np.ndarray, slots: np.ndarray, base: np.uint64, dist: np.ndarray,
                   mocap_pos: np.ndarray, mocap_quat: np.ndarray, rows: np.ndarray,
                   efc_address: np.ndarray, qpos: np.ndarray, qvel: np.ndarray,
                   act: np.ndarray, ctrl: np.ndarray, bias: np.ndarray, passive: np.ndarray,
                   servo_index: np.ndarray, servo: np.ndarray, servo_start: np.ndarray,
                   hold: bool,
                   nstep: int, endpoints: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Put the human's mocap bodies ``rows`` at the capsule poses of ``endpoints`` (23, 2, 3)
    (:func:`~hri_safety_gym.envs.human.kernels.capsule_poses`), then run ``nstep`` physics
    steps. Returns the poses (positions (23, 3), quaternions (23, 4)) and :data:`NO_CONTACT`,
    :data:`CONTACT` (the last step ended with an active contact) or :data:`STALE` (the views
    are stale: nothing stepped)."""
    pos, quat = capsule_poses(endpoints)
    if not _valid(ncon, pointers, slots, base, dist.size):
        return pos, quat, STALE
    for s in range(rows.size):
        r = rows[s]
        for j in range(3):
            mocap_pos[r, j] = pos[s, j]
        for j in range(4):
            mocap_quat[r, j] = quat[s, j]
    for _ in range(nstep):
        _step(functions, model, data, qpos, qvel, act, ctrl, bias, passive, servo_index, servo,
              servo_start, hold)
    if not _valid(ncon, pointers, slots, base, dist.size):
        return pos, quat, STALE
    return pos, quat, CONTACT if _active_contact(ncon, dist, efc_address) else NO_CONTACT


NOT_MEASURED = -2
"""What :func:`place_step_and_measure` reports for the measurement when it did not run (the
physics steps ended in contact, or did not run)."""


@jit
def place_step_and_measure(functions: np.ndarray, model: int, data: int, ncon: np.ndarray,
                           pointers: np.ndarray, slots: np.ndarray, base: np.uint64,
                           dist: np.ndarray, mocap_pos: np.ndarray, mocap_quat: np.ndarray,
                           rows: np.ndarray, efc_address: np.ndarray, qpos: np.ndarray,
                           qvel: np.ndarray, act: np.ndarray, ctrl: np.ndarray,
                           bias: np.ndarray, passive: np.ndarray, servo_index: np.ndarray,
                           servo: np.ndarray, servo_start: np.ndarray, hold: bool,
                           full_reach: float,
                           gap: np.ndarray, margin: np.ndarray, geoms: np.ndarray,
                           bodies: np.ndarray, contact_pos: np.ndarray, frame: np.ndarray,
                           geom: np.ndarray, is_robot_geom: np.ndarray, geom_body: np.ndarray,
                           segment_of_geom: np.ndarray, out_ids: np.ndarray, nstep: int,
                           endpoints: np.ndarray, reach: float, out: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray, int, int]:
    """:func:`place_and_step`, then, when its last step ended without an active contact,
    :func:`measure` (the caller reads a contact's forces before it measures). Returns the
    fields of :class:`PlacedSteps`: the poses, the steps' status and the measurement's result
    (:data:`NOT_MEASURED` when it did not run)."""
    pos, quat, status = place_and_step(functions, model, data, ncon, pointers, slots, base,
                                       dist, mocap_pos, mocap_quat, rows, efc_address, qpos,
                                       qvel, act, ctrl, bias, passive, servo_index, servo,
                                       servo_start, hold, nstep, endpoints)
    if status != NO_CONTACT:
        return pos, quat, status, NOT_MEASURED
    found = measure(functions, model, data, ncon, pointers, slots, base, dist, full_reach, gap,
                    margin, geoms, bodies, contact_pos, frame, geom, is_robot_geom, geom_body,
                    segment_of_geom, out_ids, reach, out)
    return pos, quat, status, found
