"""The one error type for bad input, and the small checks that raise it.

Every refusal names the field (a dotted path such as ``physics.rho``), the value
given and what is allowed, so a user can fix a scene file or a ``--set`` override
without reading code. Methods validate their own numerics sections with the same
helpers, so all messages read alike.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any


class SceneError(ValueError):
    """Bad input: a scene file, an override, or a method's numerics section.

    Attributes
    ----------
    field : str
        Dotted path of the offending field, e.g. ``"physics.rho"``.
    value : Any
        The value given.
    allowed : str
        What would have been accepted.
    """

    def __init__(self, field: str, value: Any, allowed: str, *, source: str | None = None):
        self.field = field
        self.value = value
        self.allowed = allowed
        self.source = source
        super().__init__(self._text(field, value, allowed, source))

    @staticmethod
    def _text(field: str, value: Any, allowed: str, source: str | None) -> str:
        """The one-line message: ``field = value in source: allowed``."""
        where = f" in {source}" if source else ""
        return f"{field} = {_show(value)}{where}: {allowed}"

    def __reduce__(self):
        # The default pickling calls ``cls(*self.args)`` with the one message string, which this
        # __init__ refuses; a run refused inside a sweep's worker process must reach the parent.
        return _restore, (type(self), self.args, dict(self.__dict__))


def _restore(cls, args, state):
    err = cls.__new__(cls)
    err.args = args
    err.__dict__.update(state)
    return err


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def check_keys(table: Mapping, allowed: Mapping | set | list, path: str) -> None:
    """Refuse keys of ``table`` that are not in ``allowed``."""
    if not isinstance(table, Mapping):
        raise SceneError(path, table, "must be a table")
    for key in table:
        if key not in allowed:
            names = ", ".join(sorted(allowed)) or "(none)"
            raise SceneError(f"{path}.{key}" if path else key, table[key], f"unknown key; allowed here: {names}")


def number(
    value: Any,
    field: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """A finite real number in [lo, hi] (or open ends), returned as float.

    Booleans are refused: TOML ``true`` is not the number 1.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(field, value, f"must be a number{_range(lo, hi, lo_open, hi_open, unit)}")
    x = float(value)
    if not math.isfinite(x):
        raise SceneError(field, value, f"must be finite{_range(lo, hi, lo_open, hi_open, unit)}")
    bad_lo = lo is not None and (x <= lo if lo_open else x < lo)
    bad_hi = hi is not None and (x >= hi if hi_open else x > hi)
    if bad_lo or bad_hi:
        raise SceneError(field, value, "must be " + _range(lo, hi, lo_open, hi_open, unit).strip())
    return x


def integer(value: Any, field: str, *, lo: int | None = None, hi: int | None = None) -> int:
    """An integer in [lo, hi]; floats with integral value are refused to keep files honest."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise SceneError(field, value, f"must be an integer{_range(lo, hi, False, False, '')}")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise SceneError(field, value, f"must be an integer{_range(lo, hi, False, False, '')}")
    return int(value)


def choice(value: Any, field: str, options: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in options:
        raise SceneError(field, value, "must be one of " + ", ".join(repr(o) for o in options))
    return value


def string(value: Any, field: str) -> str:
    if not isinstance(value, str):
        raise SceneError(field, value, "must be a string")
    return value


def boolean(value: Any, field: str) -> bool:
    if not isinstance(value, bool):
        raise SceneError(field, value, "must be true or false")
    return value


def point(value: Any, field: str) -> tuple[float, float]:
    """An (x, y) pair of finite numbers, metres."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise SceneError(field, value, "must be a pair [x, y] of numbers (m)")
    return (number(value[0], f"{field}[0]", unit="m"), number(value[1], f"{field}[1]", unit="m"))


def _range(lo, hi, lo_open, hi_open, unit) -> str:
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        return f" in {left}{_num(lo)}, {_num(hi)}{right}{u}"
    if lo is not None:
        return f" {'>' if lo_open else '>='} {_num(lo)}{u}"
    if hi is not None:
        return f" {'<' if hi_open else '<='} {_num(hi)}{u}"
    return f"{u}" if not unit else f" ({unit})"


def _num(x: float) -> str:
    return f"{x:g}"
