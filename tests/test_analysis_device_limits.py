"""Device limits: every non-physical parameter refused by name, and the constraint names they
define (order, groups, disabling and enabling), checked against lists written out here."""
from __future__ import annotations

import math

import pytest

from thrustvec_opt import Geometry
from thrustvec_opt.analysis import constraints
from thrustvec_opt.analysis.constraints import default_constraints
from thrustvec_opt.analysis.device_limits import GROUPS, Capsule, DeviceLimits, constraint_names
from thrustvec_opt.errors import DeviceLimitsError


@pytest.mark.parametrize("kwargs, word", [
    ({"bar_radius": -0.001}, "bar_radius"),
    ({"clearance": -1e-6}, "clearance"),
    ({"assembly_margin": -0.001}, "assembly_margin"),
    ({"cone_limit": 0.0}, "cone_limit"),
    ({"cone_limit": math.pi}, "cone_limit"),
    ({"cone_limit": float("nan")}, "cone_limit"),
    ({"singularity_margin": 1.0}, "singularity_margin"),
    ({"singularity_margin": -0.1}, "singularity_margin"),
    ({"disabled": ("no_such_constraint",)}, "no_such_constraint"),
    ({"disabled": ("assembly",)}, "assembly"),
    ({"disabled": "cone"}, "disabled"),
    ({"joint_axes": ((0, 0, 1), (0, 0, 0), (0, 0, 1))}, "joint_axes[1]"),
    ({"bodies": (Capsule("a", (0, 0, 0), (0, 0, 0.01), 0.001),) * 2}, "duplicate"),
])
def test_bad_limits_rejected(kwargs, word):
    with pytest.raises(DeviceLimitsError, match=word.replace("[", r"\[").replace("]", r"\]")) as err:
        DeviceLimits(**kwargs)
    assert isinstance(err.value, ValueError)


def test_bad_capsule_rejected():
    with pytest.raises(DeviceLimitsError, match="radius"):
        Capsule("spindle", (0, 0, 0), (0, 0, 0.05), -0.002)
    with pytest.raises(DeviceLimitsError, match="length"):
        Capsule("spindle", (0, 0, 0.01), (0, 0, 0.01), 0.002)
    with pytest.raises(DeviceLimitsError, match="name"):
        Capsule("bad name!", (0, 0, 0), (0, 0, 0.05), 0.002)


def test_disabled_groups_and_names():
    cs = default_constraints(Geometry.paper(), DeviceLimits(disabled=("cone", "clearance_bar2_hub")))
    assert not any(n.startswith("cone_") for n in cs.names)
    assert "clearance_bar2_hub" not in cs.names and "clearance_bar1_hub" in cs.names
    assert "paper_s5" not in default_constraints(Geometry.paper()).names
    assert set(DeviceLimits().only("stroke").disabled) == {"cone", "clearance", "singularity", "paper_s5",
                                                          "paper_s5_spindle"}


def test_the_names_of_the_default_limits_in_their_order():
    names = constraint_names()
    assert names[:10] == ("assembly_bar1", "assembly_bar2", "assembly_bar3", "stroke_min_d2", "stroke_max_d2",
                          "stroke_min_d3", "stroke_max_d3", "cone_S1", "cone_S2", "cone_S3")
    bodies = ("spindle", "motor", "hub")
    assert names[10:19] == tuple(f"clearance_bar{i}_{b}" for i in (1, 2, 3) for b in bodies)
    assert names[19:] == ("clearance_bar1_bar2", "clearance_bar1_bar3", "clearance_bar2_bar3", "singularity",
                          "paper_s5", "paper_s5_spindle")
    # the paper's criteria are off by default; listed with include_disabled
    assert constraint_names(DeviceLimits()) == names[:-2]
    assert constraint_names(DeviceLimits(), include_disabled=True) == names
    # every name belongs to the group its prefix says (paper_s5_spindle to its own group)
    for name in names:
        assert any(name == g or name.startswith(g + "_") for g in GROUPS), name


def test_the_names_follow_the_bodies():
    limits = DeviceLimits(bodies=(Capsule("gearbox", (0, 0, 0.01), (0, 0, 0.04), 0.01),))
    clearance = [n for n in constraint_names(limits) if n.startswith("clearance_")]
    assert clearance == ["clearance_bar1_gearbox", "clearance_bar2_gearbox", "clearance_bar3_gearbox",
                         "clearance_bar1_bar2", "clearance_bar1_bar3", "clearance_bar2_bar3"]


def test_enabling_removes_only_the_names_given():
    assert DeviceLimits().enabling("paper_s5").disabled == ("paper_s5_spindle",)
    # a constraint of a disabled group stays disabled until the group is enabled
    limits = DeviceLimits(disabled=("cone",)).enabling("cone_S1")
    assert limits.disabled == ("cone",) and "cone_S1" not in constraint_names(limits)
    assert "cone_S1" in constraint_names(limits.enabling("cone"))
    with pytest.raises(DeviceLimitsError, match="unknown constraint group 'cones'"):
        DeviceLimits().only("cones")


def test_joint_axes_are_normalised_and_replace_validates():
    limits = DeviceLimits(joint_axes=((0, 0, 2), (3, 0, 4), (0, -5, 0)))
    assert limits.joint_axes == ((0.0, 0.0, 1.0), (0.6, 0.0, 0.8), (0.0, -1.0, 0.0))
    assert limits.replace(clearance=0.002).clearance == 0.002
    with pytest.raises(DeviceLimitsError, match="clearance"):
        limits.replace(clearance=-0.002)
    assert hash(DeviceLimits()) == hash(DeviceLimits())  # frozen: a cache key of the constraint sets


def test_the_constraints_module_still_offers_the_limits():
    # thrustvec_opt.constraints of the flat layout (now analysis.constraints) defined them
    for name in ("Capsule", "DeviceLimits", "constraint_names", "GROUPS", "DEFAULT_BODIES"):
        assert name in constraints.__all__
    assert (constraints.DeviceLimits, constraints.Capsule, constraints.constraint_names) == (
        DeviceLimits, Capsule, constraint_names)
