"""The sweep's metric hook: ``sweep(grid, metrics=M)`` evaluates a caller's metrics object.

Checked independently of the engine: every row equals a direct call of the metrics object at the
point's design (built here by hand from the grid values); the object is checked before any work
(each bad declaration raises a ValueError subclass naming the value); the store resumes a sweep
of the same metrics bit for bit and refuses one of another metric set; the default metrics
behave as before (their store key is the one the old code computed).
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math

import numpy as np
import pytest
from metric_helpers import ReachMetrics, Unstable, WrongReturn

from thrustvec_opt import Geometry
from thrustvec_opt.analysis.constraints import DeviceLimits
from thrustvec_opt.errors import GeometryError, InputError, InputTypeError, SweepStoreError
from thrustvec_opt.studies import design
from thrustvec_opt.studies.design import METRICS, SWEEPABLE, load_table, open_store, save_table, sweep, table_dtype
from thrustvec_opt.studies.metrics import SweepMetrics, metric_spec, metric_units

GRID = {"r": [0.06, 0.07, 0.075], "gain": [0.5, 3.0], "stroke_max": [0.06, 0.09]}


def _direct(metrics, row) -> dict:
    """The metrics of a row's point, by hand: the base geometry with the row's design values."""
    g = Geometry.paper().replace(r=float(row["r"]), stroke_max=float(row["stroke_max"]))
    return metrics(g, DeviceLimits(), gain=float(row["gain"]))


@pytest.mark.parametrize("runner", ["serial", "threads", "processes"])
def test_a_custom_metric_sweep_returns_the_numbers_of_direct_calls(runner):
    m = ReachMetrics(weight=1.5)
    kw = {"max_workers": 1} if runner == "serial" else {"max_workers": 2} if runner == "processes" else {}
    if runner == "threads":
        with cf.ThreadPoolExecutor(max_workers=2) as ex:
            table = sweep(GRID, metrics=m, executor=ex, progress=False)
    else:
        table = sweep(GRID, metrics=m, progress=False, **kw)
    assert table.dtype.names == ("r", "gain", "stroke_max", "span", "lever", "error")
    assert table.size == 12
    # grid order: the first name varies slowest (itertools.product)
    assert table["r"].tolist() == [0.06] * 4 + [0.07] * 4 + [0.075] * 4
    assert table["gain"].tolist()[:4] == [0.5, 0.5, 3.0, 3.0]
    for row in table:
        if row["r"] < 0.062:   # the metric raises there: a row with its error, NaN metrics
            assert row["error"].startswith("RuntimeError: r = 0.06 m is too small")
            assert np.isnan(row["span"]) and np.isnan(row["lever"])
            continue
        assert row["error"] == ""
        want = _direct(m, row)
        assert row["span"] == want["span"] and row["lever"] == want["lever"]   # bit for bit
        # and the numbers themselves, from the geometry's definition
        assert row["span"] == pytest.approx(row["stroke_max"] - Geometry.paper().stroke_min, rel=1e-15)
        assert row["lever"] == pytest.approx(row["gain"] * row["r"] * 1.5, rel=1e-15)


def test_the_object_defaults_stand_for_parameters_the_grid_does_not_vary():
    m = ReachMetrics(gain=4.0)
    table = sweep({"r": [0.07]}, metrics=m, progress=False, max_workers=1)
    assert table.dtype.names == ("r", "span", "lever", "error")
    assert table["lever"][0] == pytest.approx(4.0 * 0.07, rel=1e-15)


def test_design_values_are_checked_by_the_design_rules_and_extra_ones_by_the_metrics():
    m = ReachMetrics()
    with pytest.raises(GeometryError, match="1e\\+308"):
        sweep({"r": [1e308], "gain": [1.0]}, metrics=m, progress=False)
    with pytest.raises(ValueError, match="gain: -1 1/s must be >= 0"):
        sweep({"r": [0.07], "gain": [-1.0, 2.0]}, metrics=m, progress=False)
    with pytest.raises(InputError, match="gain: the value 2 1/s is given more than once"):
        sweep({"gain": [2.0, 2.0]}, metrics=m, progress=False)
    with pytest.raises(InputError, match="cannot sweep 'speed'.*gain"):
        sweep({"speed": [1.0]}, metrics=m, progress=False)
    # without the metrics, an extra parameter is unknown, as before
    with pytest.raises(InputError, match="cannot sweep 'gain'"):
        sweep({"gain": [1.0]}, progress=False)
    # only extra parameters: a grid without any design parameter is fine
    table = sweep({"gain": [1.0, 2.0]}, metrics=m, progress=False, max_workers=1)
    assert table["lever"].tolist() == [Geometry.paper().r * 1.0, Geometry.paper().r * 2.0]


@dataclasses.dataclass(frozen=True)
class _Declared:
    """A metrics object with any declaration (module level: it pickles)."""

    names: tuple = ("a",)
    units: tuple = ("1",)
    parameters: tuple = ()
    parameter_units: tuple = ()

    def __call__(self, geometry, limits, **values):
        return {n: 1.0 for n in self.names}


@pytest.mark.parametrize("decl, error, match", [
    ({"names": ()}, InputError, "names is empty"),
    ({"names": ("a", "a"), "units": ("1", "1")}, InputError, "'a' is declared twice"),
    ({"names": ("error",)}, InputError, "'error' is reserved"),
    ({"names": ("index",)}, InputError, "'index' is reserved"),
    ({"names": ("two words",)}, InputError, "'two words' is not a valid field name"),
    ({"names": ("a", "b")}, InputError, "2 names but 1 units"),
    ({"names": ("r",)}, InputError, "'r' is already a design parameter"),
    ({"parameters": ("cone_limit",), "parameter_units": ("rad",)}, InputError, "'cone_limit' is already a design"),
    ({"parameters": ("a",), "parameter_units": ("1",)}, InputError, "'a' is both a metric and a parameter"),
    ({"parameters": ("p",)}, InputError, "1 parameters but 0 units"),
    ({"names": "a"}, InputTypeError, "names must be a tuple of strings"),
    ({"names": (1,)}, InputTypeError, "must hold strings"),
])
def test_bad_declarations_are_refused_before_any_work_naming_the_value(decl, error, match):
    with pytest.raises(error, match=match):
        sweep({"r": [0.07]}, metrics=_Declared(**decl), progress=False, max_workers=1)


def test_objects_that_cannot_be_sent_to_workers_or_resumed_are_refused():
    with pytest.raises(InputTypeError, match="must be callable"):
        sweep({"r": [0.07]}, metrics=object(), progress=False)
    with pytest.raises(InputTypeError, match="must declare 'names'"):
        sweep({"r": [0.07]}, metrics=lambda g, lim: {}, progress=False)

    class Local(ReachMetrics):   # defined in a function: pickle cannot find it by name
        pass

    with pytest.raises(InputTypeError, match="does not pickle .*module-level class"):
        sweep({"r": [0.07]}, metrics=Local(), progress=False)
    with pytest.raises(InputError, match="names a memory address.*identity"):
        sweep({"r": [0.07]}, metrics=Unstable(), progress=False)
    # ... which an explicit identity cures
    u = Unstable()
    u.identity = "unstable v1"
    assert metric_spec(u, SWEEPABLE).identity.endswith("Unstable unstable v1")
    assert isinstance(ReachMetrics(), SweepMetrics)


def test_a_wrong_return_is_the_point_error():
    table = sweep({"r": [0.07]}, metrics=WrongReturn(), progress=False, max_workers=1)
    assert table["error"][0].startswith("InputError: metrics WrongReturn returned the names ['a']: missing ['b']")
    assert np.isnan(table["a"][0]) and np.isnan(table["b"][0])


def test_the_store_resumes_the_same_metrics_and_refuses_another_set(tmp_path, monkeypatch):
    m = ReachMetrics(weight=2.0)
    store = tmp_path / "s.sweep"
    full = sweep(GRID, metrics=m, progress=False, max_workers=1)
    # a partial store: the first 5 points only (as a stopped run leaves it)
    with open_store(store, GRID, metrics=m) as st:
        rows = np.zeros(5, dtype=design._row_dtype(list(GRID), metric_spec(m, SWEEPABLE)))
        rows["index"] = np.arange(5)
        for n in full.dtype.names:
            rows[n] = full[n][:5]
        st.append(rows)
    calls = []
    real = design.metric_spec

    def counting(metrics, sweepable):
        spec = real(metrics, sweepable)
        inner = spec.evaluate

        def evaluate(g, lim, values):
            calls.append(1)
            return inner(g, lim, values)

        object.__setattr__(spec, "evaluate", evaluate)
        return spec

    monkeypatch.setattr(design, "metric_spec", counting)
    resumed = sweep(GRID, metrics=m, store=store, progress=False, max_workers=1)
    monkeypatch.undo()
    assert len(calls) == full.size - 5   # only the missing points were computed
    for n in full.dtype.names:
        assert np.array_equal(resumed[n], full[n], equal_nan=n != "error")
    # another metric set (another weight: another identity) on the same grid is refused
    with pytest.raises(SweepStoreError, match="same grid .* resolution, metrics or package version"):
        sweep(GRID, metrics=ReachMetrics(weight=3.0), store=store, progress=False, max_workers=1)
    # and a store of the default metrics is refused to a custom set, and the other way round
    grid = {"r": [0.065, 0.07]}
    sweep(grid, store=tmp_path / "d.sweep", progress=False, max_workers=1)
    with pytest.raises(SweepStoreError, match="metrics or package version"):
        sweep(grid, metrics=m, store=tmp_path / "d.sweep", progress=False, max_workers=1)
    sweep(grid, metrics=m, store=tmp_path / "c.sweep", progress=False, max_workers=1)
    with pytest.raises(SweepStoreError, match="metrics or package version"):
        sweep(grid, store=tmp_path / "c.sweep", progress=False, max_workers=1)


def test_the_default_metrics_are_unchanged():
    g, lim, res = Geometry.paper(), DeviceLimits(), math.radians(1.0)
    # the store key's context is the one the code before the hook computed (old stores resume)
    assert design._context_text(g, lim, res).endswith(f"; {lim!r}; resolution {res!r}; metrics {METRICS}")
    assert table_dtype(["r"]).names == ("r",) + METRICS + ("error",)
    assert table_dtype(["r"], ReachMetrics()).names == ("r", "span", "lever", "error")
    # a custom set's context names it, and differs between identities
    a = design._context_text(g, lim, res, metric_spec(ReachMetrics(weight=1.0), SWEEPABLE))
    b = design._context_text(g, lim, res, metric_spec(ReachMetrics(weight=2.0), SWEEPABLE))
    assert "metric_helpers.ReachMetrics ReachMetrics(weight=1.0" in a and a != b


def test_a_custom_table_saves_with_its_units(tmp_path):
    m = ReachMetrics()
    table = sweep({"r": [0.065, 0.07], "gain": [1.0]}, metrics=m, progress=False, max_workers=1)
    path = tmp_path / "t.csv"
    save_table(table, path, units=metric_units(m))
    header = path.read_text().splitlines()[0]
    assert header == "r [m],gain [1/s],span [m],lever [m/s],error"
    back = load_table(path)
    for n in table.dtype.names:
        assert np.array_equal(back[n], table[n])
