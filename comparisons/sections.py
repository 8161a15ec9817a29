"""Every method section of a scene checked, whatever method runs.

A scene carries one section of numerics per method (``[sph]``, ``[dem]``, ``[pymunk]``,
``[grid]``) and each method validates only its own, so without this a typo in another method's
section (``--method dem --set sph.CC=0.05``) would pass unseen. :func:`check` refuses an unknown
key of any method section, naming the key, the section and the keys allowed there;
:func:`foreign` lists the overrides of sections the chosen method does not read, which ``run``
warns about and ``sweep`` refuses (a sweep over such a key gives identical cases).

A method's keys are its ``<package>.numerics`` module's ``<METHOD>_KEYS`` (``DEM_KEYS`` and
``PYMUNK_KEYS`` of ``dem.numerics``) or, for the one method of a package, its ``KEYS``.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable

import scenes
from scenes.errors import check_keys

from .methods import METHODS, package_of


def keys(method: str) -> tuple[str, ...]:
    """The keys ``method``'s section of a scene accepts."""
    module = importlib.import_module(f"{package_of(method)}.numerics")
    return tuple(getattr(module, f"{method.upper()}_KEYS", None) or module.KEYS)


def check(scene: scenes.Scene, method: str) -> None:
    """Refuse an unknown key of any method section of ``scene`` (the run's own too).

    Raises
    ------
    SceneError
        Naming ``section.key``, the value and the keys allowed in that section.
    """
    for other in METHODS:
        table = scene.sections.get(other) or {}
        try:
            check_keys(table, set(keys(other)), other)
        except scenes.SceneError as err:
            if other == method:
                raise
            raise scenes.SceneError(
                err.field,
                err.value,
                err.allowed + f" (every method's section is "
                f"checked, although this {method} run does not read [{other}])",
            ) from None


def foreign(overrides: Iterable[str], method: str) -> list[str]:
    """The ``section.key=value`` overrides of a method section that ``method`` does not read."""
    out = []
    for text in overrides:
        key, _ = scenes.parse_override(text)
        section = key.split(".")[0]
        if section in METHODS and section != method:
            out.append(text)
    return out
