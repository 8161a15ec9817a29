"""Shared scenes for the DEM tests: small, explicit, fast."""

import pytest

import scenes


def lone_floe(overrides=None, diameter=6000.0, u=0.0, v=0.0, t_end=86400.0, interval=None):
    """The free-drift physics with one explicit floe at the origin (no coast)."""
    over = {
        "ice.floes": [{"x": 0.0, "y": 0.0, "diameter": diameter, "u": u, "v": v}],
        "time.t_end": t_end,
        "time.output_interval": interval or t_end,
    }
    data, label = scenes.read_table("free_drift")
    data["ice"].pop("region")
    return scenes.Scene.from_dict(scenes.apply_overrides(data, {**over, **(overrides or {})}), source=label)


@pytest.fixture
def two_floes():
    return scenes.load("two_floes")


@pytest.fixture
def make_lone_floe():
    """Factory of one-floe scenes: ``make_lone_floe(overrides, diameter, u, v, t_end)``."""
    return lone_floe
