"""ActuatorLimits: per-axis limits, mm helpers, refusal of non-physical values naming the field.
"""
from __future__ import annotations

import pytest

from thrustvec_opt.planning import (
    ActuatorLimits,
    ActuatorLimitsError,
)


# ----------------------------------------------------------------------------- limits
@pytest.mark.parametrize("field,value", [("v_max", 0.0), ("a_max", -1.0), ("j_max", float("nan")),
                                         ("v_max", (0.1, 0.0)), ("a_max", float("inf"))])
def test_limits_reject_non_physical_values_naming_the_field(field, value):
    kw = {"v_max": 0.05, "a_max": 0.2, "j_max": 2.0, field: value}
    with pytest.raises(ActuatorLimitsError, match=field):
        ActuatorLimits(**kw)
    assert issubclass(ActuatorLimitsError, ValueError)


def test_limits_per_axis_and_mm():
    lim = ActuatorLimits.from_mm((50, 40), 200, 2000)
    assert lim.v_max == (0.05, 0.04) and lim.a_max == (0.2, 0.2) and lim.j_max == (2.0, 2.0)




@pytest.mark.parametrize("name, lo, hi", [("v_max", 1e-5, 10.0), ("a_max", 1e-4, 1e4), ("j_max", 1e-3, 1e7),
                                          ("f_max", 1e-3, 1e6)])
def test_every_limit_has_a_physical_range(name, lo, hi):
    # issue 24, item 12: from_mm(1e308, ...) and from_mm(1e-320, ...) were accepted
    base = {"v_max": 0.05, "a_max": 0.2, "j_max": 2.0}
    for ok in (lo, hi, (lo, hi)):
        ActuatorLimits(**{**base, name: ok})
    for bad in (lo * 0.999, hi * 1.001, 1e-320, 1e308, 0.0, -lo):
        with pytest.raises(ActuatorLimitsError, match=rf"ActuatorLimits\.{name}\[d[23]\] must be a number in \["):
            ActuatorLimits(**{**base, name: bad})
    if name != "f_max":
        with pytest.raises(ActuatorLimitsError, match=name):
            ActuatorLimits.from_mm(**{**{k: v * 1000 for k, v in base.items()}, name: 1e308})
    # limits derived from validated ones (the planner's margins) may sit just below a floor
    assert ActuatorLimits(**{**base, name: lo * 0.98}, derived=True).field(name) == (lo * 0.98, lo * 0.98)
