"""Scene files: the shipped ones, reading a TOML file, and the ``section.key=value`` overrides
(the CLI's ``--set``) applied to its tables before validation, so an override is checked exactly
like the file itself; a key of one table of an array (``[[coasts]]``, ``[[gates]]``, ...) is
overridden by its index, ``coasts.1.points=[[...], ...]``."""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import SceneError
from .scene import ARRAY_SECTIONS, SECTIONS, Scene


def available() -> list[str]:
    """Names of the scene files shipped with the package."""
    return sorted(p.name[:-5] for p in resources.files("scenes").joinpath("data").iterdir() if p.name.endswith(".toml"))


def read_table(name_or_path: str | Path) -> tuple[dict, str]:
    """The raw TOML tables of a shipped scene (by name) or a file (by path)."""
    text_path = Path(name_or_path)
    if isinstance(name_or_path, str) and name_or_path in available():
        source = resources.files("scenes").joinpath("data", f"{name_or_path}.toml")
        label = f"{name_or_path} (shipped scene)"
        raw = source.read_text(encoding="utf-8")
    elif text_path.is_file():
        label = str(text_path)
        try:
            raw = text_path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise SceneError("scene", str(text_path), f"cannot be read: {err}") from None
    else:
        raise SceneError(
            "scene",
            str(name_or_path),
            "is neither a shipped scene (" + ", ".join(available()) + ") nor a file",
        )
    try:
        return tomllib.loads(raw), label
    except tomllib.TOMLDecodeError as err:
        raise SceneError("scene", label, f"is not valid TOML: {err}") from None


def parse_override(text: str) -> tuple[str, Any]:
    """``section.key=value`` to (``section.key``, value); the value is read as TOML, else a string."""
    if not isinstance(text, str) or "=" not in text:
        raise SceneError("--set", text, "must look like section.key=value, e.g. sph.C=0.01")
    key, _, value = text.partition("=")
    key = key.strip()
    parts = key.split(".")
    if len(parts) < 2 or not all(p.strip() for p in parts):
        raise SceneError("--set", text, "the key must be section.key, e.g. sph.C or coast.corners")
    value = value.strip()
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    return key, parsed


def apply_overrides(data: dict, overrides: Mapping[str, Any] | Iterable[str] | None) -> dict:
    """A copy of ``data`` with dotted-key overrides applied."""
    out = copy.deepcopy(data)
    if not overrides:
        return out
    items = list(overrides.items() if isinstance(overrides, Mapping) else (parse_override(o) for o in overrides))
    keys = {k for k, _ in items}
    if "time.t_end" in keys and isinstance(out.get("time"), dict):
        # An end time given for the run ends every method there (TimeSpec.t_end_by_method).
        for k in [k for k in out["time"] if k.startswith("t_end_") and f"time.{k}" not in keys]:
            del out["time"][k]
    for key, value in items:
        parts = key.split(".")
        if parts[0] not in SECTIONS:
            raise SceneError(
                key,
                value,
                "unknown section; overridable sections: "
                + ", ".join(s for s in SECTIONS if s not in ARRAY_SECTIONS)
                + " and, by index, "
                + ", ".join(f"{s}.<i>.key" for s in ARRAY_SECTIONS),
            )
        node, first = out, 0
        if parts[0] in ARRAY_SECTIONS:
            # An array of tables is overridden one table at a time, by its index: coasts.1.points=...
            tables = out.get(parts[0])
            n = len(tables) if isinstance(tables, list) else 0
            if len(parts) < 3 or not parts[1].isdigit() or int(parts[1]) >= n:
                raise SceneError(
                    key,
                    value,
                    f"{parts[0]} is an array of {n} tables [[{parts[0]}]]: override one "
                    f"key of one of them by its index, {parts[0]}.<i>.key with 0 <= i < {n}",
                )
            node, first = tables[int(parts[1])], 2
            if not isinstance(node, dict):
                raise SceneError(".".join(parts[:2]), node, "is not a table, so it has no sub-keys")
        for i, part in enumerate(parts[first:-1], first):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise SceneError(".".join(parts[: i + 1]), child, "is not a table, so it has no sub-keys")
            node = child
        node[parts[-1]] = value
    return out


def load(name_or_path: str | Path, overrides: Mapping[str, Any] | Iterable[str] | None = None, precheck=None) -> Scene:
    """Read, override and validate a scene.

    Parameters
    ----------
    name_or_path : str or Path
        A shipped scene name (see :func:`available`) or a path to a TOML file.
    overrides : mapping or iterable of str, optional
        ``{"sph.C": 0.01}`` or ``["sph.C=0.01", "coast.corners=sharp"]``.
    precheck : callable, optional
        ``precheck(scene)`` sees the validated scene before its lattice is built (see
        :meth:`Scene.from_dict`).

    Raises
    ------
    SceneError
        With the field, the value and what is allowed.
    """
    data, label = read_table(name_or_path)
    return Scene.from_dict(apply_overrides(data, overrides), source=label, precheck=precheck)
