import dataclasses
import math

import pytest

from thrustvec_opt import Geometry, GeometryError


def test_paper_preset_values():
    g = Geometry.paper()
    assert (g.l1, g.l2, g.l3, g.r, g.R) == (0.140, 0.140, 0.140, 0.075, 0.150)


def test_frozen_and_hashable():
    g = Geometry.paper()
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.r = 0.1
    assert hash(g) == hash(Geometry.paper())
    assert g == Geometry.paper().replace(name="other")  # name is a label, not geometry


@pytest.mark.parametrize("field", ["l1", "l2", "l3", "r", "R"])
@pytest.mark.parametrize("value", [0.0, -0.01, math.nan, math.inf])
def test_rejects_non_positive_or_non_finite(field, value):
    with pytest.raises(GeometryError, match=field):
        Geometry.paper().replace(**{field: value})


def test_rejects_non_numbers():
    with pytest.raises(GeometryError, match="l1"):
        Geometry.paper().replace(l1="140")
    with pytest.raises(GeometryError, match="r"):
        Geometry.paper().replace(r=True)


@pytest.mark.parametrize("field", ["l1", "l2", "l3"])
def test_rejects_bar_that_cannot_close_at_home(field):
    # |R - r| = 75 mm: a 75 mm bar only just reaches, a shorter one cannot.
    with pytest.raises(GeometryError, match=rf"cannot assemble at the home pose: Geometry.{field}"):
        Geometry.paper().replace(**{field: 0.075})
    Geometry.paper().replace(**{field: 0.0751})


def test_stroke_range_must_contain_home():
    with pytest.raises(GeometryError, match="stroke_min"):
        Geometry.paper().replace(stroke_min=0.01)
    with pytest.raises(GeometryError, match="stroke_max"):
        Geometry.paper().replace(stroke_max=-0.01, stroke_min=-0.05)


def test_dict_round_trip_and_unknown_keys():
    g = Geometry.table1()
    assert Geometry.from_dict(g.to_dict()) == g
    with pytest.raises(GeometryError, match="bogus"):
        Geometry.from_dict({**g.to_dict(), "bogus": 1})
    with pytest.raises(GeometryError, match="unknown geometry preset"):
        Geometry.preset("nope")


def test_a_changed_preset_is_no_longer_named_as_the_preset():
    # issue 26, item 6: Geometry.table1().replace(r=...) kept the name "table1"
    from thrustvec_opt import Geometry

    t = Geometry.table1()
    assert t.replace(r=0.062).name == "table1+custom"
    assert t.replace(r=0.062, name="prototype").name == "prototype"
    assert t.replace(r=t.r).name == "table1"   # the same numbers are still the preset
    assert Geometry.paper().replace(stroke_max=0.09).name == "paper+custom"
    own = Geometry.paper().replace(r=0.07, name="prototype")
    assert own.replace(r=0.071).name == "prototype"   # a user's own name stays theirs
