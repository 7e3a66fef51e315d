"""Exceptions raised by hri-safety-gym.

Every error names the offending argument and the accepted range or choices, so a user can fix the
call without reading the source.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class HRISafetyError(Exception):
    """Base class of every error raised by hri-safety-gym."""


class ParameterError(HRISafetyError, ValueError):
    """A parameter is outside its accepted range or has the wrong shape."""


class UnknownNameError(HRISafetyError, KeyError):
    """A name (env id, method, human behaviour, sensor, ...) is not one of the valid choices.

    The message lists the valid choices, then ``hint`` (how else the name may be given), then
    the closest valid name when there is one (:func:`close_match`).
    """

    def __init__(self, kind: str, name: object, valid: Iterable[str], hint: str = "") -> None:
        self.kind, self.name, self.valid = kind, name, tuple(valid)
        self.suggestion = close_match(str(name), self.valid)
        super().__init__(f"unknown {kind} {name!r}; valid choices: {', '.join(self.valid)}"
                         + (f"; {hint}" if hint else "")
                         + (f"; did you mean {self.suggestion!r}?" if self.suggestion else ""))

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0])


class MotionFileError(HRISafetyError, ValueError):
    """A motion file (BVH, CSV, NPZ) cannot be read or mapped onto the human model."""


class WorkerError(HRISafetyError, RuntimeError):
    """A worker process of a vector env failed: its env raised (the message carries the
    worker's traceback) or the process ended (killed, crashed)."""


class Stopped(BaseException):
    """The command was stopped by a signal (SIGTERM, SIGINT). Not an :class:`HRISafetyError`
    (nor an ``Exception``), so that code recording a failed episode and going on lets it
    through, as it lets ``KeyboardInterrupt`` through."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(f"stopped by {signal_name(signum)}")


def signal_name(signum: int) -> str:
    """``15`` -> ``"SIGTERM"``."""
    import signal

    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def check_range(name: str, value: float, low: float, high: float, *, low_open: bool = False,
                high_open: bool = False) -> float:
    """Return ``value`` as float if ``low <= value <= high`` (open ends as flagged), else raise.

    Raises:
        ParameterError: naming ``name`` and the accepted interval.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    ok_low = v > low if low_open else v >= low
    ok_high = v < high if high_open else v <= high
    if not (ok_low and ok_high) or v != v:
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        raise ParameterError(f"{name} must be in {lb}{low}, {high}{hb}, got {value!r}")
    return v


def close_match(name: str, valid: Iterable[str]) -> str | None:
    """The valid name closest to ``name`` (case ignored, ``difflib.get_close_matches``),
    or None when none is close: ``"setup1"`` -> ``"Setup1"``, ``"m4"`` -> ``"M-4"``."""
    lowered = {str(v).lower(): str(v) for v in valid}
    found = difflib.get_close_matches(name.lower(), lowered, n=1)
    return lowered[found[0]] if found else None


def check_choice(kind: str, value: str, valid: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``valid``, else raise :class:`UnknownNameError`."""
    valid = tuple(valid)
    if value not in valid:
        raise UnknownNameError(kind, value, valid)
    return value
