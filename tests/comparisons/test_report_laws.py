"""REPORT.md says which rheology and drag each figure's runs use."""

from comparisons.figures import laws
from comparisons.sweep import Case


def test_each_method_is_named_with_its_law():
    line = laws(
        [
            Case("corner_coast", "sph", ()),
            Case("corner_coast", "dem", ()),
            Case("corner_coast", "sph", ("sph.C=0.05",)),
            Case("mehlmann_box", "grid", ()),
        ]
    )
    parts = line.split("; ")
    assert parts[0] == "sph: Mohr-Coulomb (the paper's, sin phi = 0.3), linear drag"
    assert parts[1] == "dem: discrete floes, linear drag"
    assert parts[2].startswith("grid: elliptical VP (e = 2, P* = 27500 N m^-2") and parts[2].endswith("quadratic drag")


def test_an_override_of_the_law_is_read():
    line = laws([Case("straight_coast", "sph", ("rheology.kind=elliptical", "rheology.e=1.5"))])
    assert line.startswith("sph: elliptical VP (e = 1.5,") and line.endswith("linear drag")
