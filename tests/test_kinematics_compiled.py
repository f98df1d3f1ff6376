"""The cached compiled batch kinematics against Mechanism (the CasADi VM)."""
from __future__ import annotations

import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from thrustvec_opt import ConvergenceError, Geometry, Mechanism, WorkspaceError
from thrustvec_opt.kinematics.compiled import CompiledFallbackWarning, CompiledKinematics, find_compiler
from thrustvec_opt.kinematics.forward import ForwardSolver
from thrustvec_opt.native import toolchain

CC = find_compiler()
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler (cc/gcc/clang, $CC or $THRUSTVEC_CC) found")
REL = 1e-12

UNEVEN = Geometry(l1=0.150, l2=0.135, l3=0.145, r=0.07, R=0.15, stroke_min=-0.06, stroke_max=0.07)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("tvcache")


@pytest.fixture(scope="module")
def ck(cache):
    if CC is None:
        pytest.skip("no C compiler")
    return CompiledKinematics(Geometry.paper(), cache_dir=cache)


def _reachable_sample(mech, n, rng):
    a = rng.uniform(0, 2 * np.pi, n)
    b = rng.uniform(0, np.radians(64), n)
    keep = mech.is_reachable(a, b)
    return a[keep], b[keep]


@needs_cc
@pytest.mark.parametrize("geom", [Geometry.paper(), UNEVEN], ids=["paper", "uneven"])
def test_batch_inverse_matches_mechanism(geom, cache):
    ck = CompiledKinematics(geom, cache_dir=cache)
    assert ck.backend == "c" and ck.library_path.is_file()
    mech = ck.mechanism
    a, b = _reachable_sample(mech, 20000, np.random.default_rng(3))
    a = np.concatenate([a, [0.0, 1.3]])
    b = np.concatenate([b, [0.0, 0.0]])
    d = ck.inverse(a, b, check_range=False)
    ref = mech.inverse(a, b, check_range=False)
    assert d.shape == ref.shape
    assert np.all(np.abs(d - ref) <= REL * np.maximum(np.abs(ref), 1e-3))
    u = np.stack([np.cos(a) * np.sin(b), np.sin(a) * np.sin(b)], axis=-1)
    dc = ck.inverse_chart(u, check_range=False)
    assert np.all(np.abs(dc - ref) <= 1e-12 + REL * np.abs(ref))  # chart and Euler: two routes, one value
    assert np.all(np.abs(dc - mech.inverse_chart(u, check_range=False)) <= REL * np.maximum(np.abs(ref), 1e-3))


@needs_cc
def test_shapes_broadcasting_and_out(ck):
    mech = ck.mechanism
    a = np.linspace(0, 2 * np.pi, 4)
    b = np.radians([[0.0], [10.0], [30.0]])
    d = ck.inverse(a, b, check_range=False)
    assert d.shape == (3, 4, 2)
    np.testing.assert_allclose(d, mech.inverse(a, b, check_range=False), rtol=REL, atol=1e-15)
    assert ck.inverse(0.4, 0.2, check_range=False).shape == (2,)
    out = np.empty((3, 4, 2))
    assert ck.inverse(a, b, out=out, check_range=False) is out
    np.testing.assert_array_equal(out, d)
    with pytest.raises(ValueError, match="out must be"):
        ck.inverse(a, b, out=np.empty((4, 3, 2)))
    # A non-contiguous view is accepted (copied to a contiguous buffer first).
    big = np.radians(np.linspace(0, 30, 40))
    np.testing.assert_allclose(ck.inverse(big[::2], big[1::2], check_range=False),
                               mech.inverse(big[::2], big[1::2], check_range=False), rtol=REL, atol=1e-15)
    assert ck.inverse_chart(np.zeros(2), check_range=False).tolist() == pytest.approx([0.0, 0.0], abs=1e-15)


def _same_error(fn_a, fn_b):
    with pytest.raises(WorkspaceError) as ea:
        fn_a()
    with pytest.raises(WorkspaceError) as eb:
        fn_b()
    assert str(ea.value) == str(eb.value)
    for attr in ("attitude", "branch", "index"):
        assert getattr(ea.value, attr) == getattr(eb.value, attr), attr
    return ea.value


@needs_cc
def test_unreachable_and_bad_inputs_raise_like_mechanism(ck):
    mech = ck.mechanism
    a = np.linspace(0, 2 * np.pi, 50)
    b = np.full(50, 0.3)
    b[17] = np.radians(80)  # a bar cannot close
    b[40] = np.radians(85)
    err = _same_error(lambda: ck.inverse(a, b, check_range=False), lambda: mech.inverse(a, b, check_range=False))
    assert err.index == 17 and err.branch.startswith("bar")
    b2 = b.copy()
    b2[30] = np.nan  # a non-finite value is reported first, as in Mechanism
    err = _same_error(lambda: ck.inverse(a, b2, check_range=False), lambda: mech.inverse(a, b2, check_range=False))
    assert "finite" in str(err)
    _same_error(lambda: ck.inverse(0.0, np.pi / 2, check_range=False), lambda: mech.inverse(0.0, np.pi / 2,
                                                                                            check_range=False))
    u = np.array([[0.1, 0.0], [0.97 * np.cos(0.3), 0.97 * np.sin(0.3)], [0.2, 0.2]])
    err = _same_error(lambda: ck.inverse_chart(u, check_range=False), lambda: mech.inverse_chart(u, check_range=False))
    assert err.index == 1
    _same_error(lambda: ck.inverse_chart([[1.0, 0.1]], check_range=False),
                lambda: mech.inverse_chart([[1.0, 0.1]], check_range=False))


@needs_cc
def test_forward_matches_mechanism(ck):
    mech = ck.mechanism
    a, b = _reachable_sample(mech, 3000, np.random.default_rng(4))
    inside = b <= np.radians(36.6)
    a, b = a[inside], b[inside]
    d = mech.inverse(a, b, check_range=False)
    res = ck.forward(d)
    ref = mech.forward(d)
    sigma_min = np.linalg.svd(mech.jacobian_chart(ref.chart), compute_uv=False)[:, -1:]
    allowed = np.maximum(REL * np.maximum(np.abs(ref.chart), 1e-3), 2 * 1e-13 / sigma_min)
    assert np.all(np.abs(res.chart - ref.chart) <= allowed)
    assert res.residual <= 1e-13
    # Round trip to the attitudes the strokes came from (inside the paper's workspace).
    n_true = np.stack([np.cos(a) * np.sin(b), np.sin(a) * np.sin(b)], axis=-1)
    assert np.max(np.abs(res.chart - n_true)) <= 1e-10
    # Warm start from the previous sample of a streamed slew (encoder readings).
    t = np.linspace(0, 1, 200)
    d_path = mech.inverse(2 * np.pi * t, np.radians(30) * t, check_range=False)
    prev = ck.forward(d_path[:-1]).chart
    warm = ck.forward(d_path[1:], guess=prev)
    np.testing.assert_allclose(warm.chart, mech.forward(d_path[1:], guess=prev).chart, rtol=0, atol=1e-11)
    # The one-point streaming path gives the same solutions and the same errors.
    for i in range(1, 200, 20):
        one = ck.forward_one(d_path[i, 0], d_path[i, 1], guess=prev[i - 1])
        np.testing.assert_allclose(one.chart, warm.chart[i - 1], rtol=0, atol=1e-11)
        assert float(one.beta) == pytest.approx(np.radians(30) * t[i], abs=1e-10)
    _same_error(lambda: ck.forward_one(0.09, -0.09), lambda: mech.forward(0.09, -0.09))


@needs_cc
def test_forward_errors_like_mechanism(ck):
    mech = ck.mechanism
    for args in [((0.09, -0.09), {}), ((0.2, 0.0), {}), ((np.nan, 0.0), {}),
                 ((0.01, 0.0), {"guess": [0.99, 0.1]})]:
        _same_error(lambda args=args: ck.forward(*args[0], **args[1]),
                    lambda args=args: mech.forward(*args[0], **args[1]))
    d = mech.inverse(1.0, np.radians(30), check_range=False)
    # A used-up iteration budget is a convergence failure, not "unreachable", in both backends
    # (only a stalled Newton with a residual > FK_UNREACHABLE_RESIDUAL means unreachable).
    for budget in (2, 4):
        with pytest.raises(ConvergenceError) as ea:
            ck.forward(d[0], d[1], max_iter=budget)
        with pytest.raises(ConvergenceError) as eb:
            mech.forward(d[0], d[1], max_iter=budget, backend="casadi")
        assert str(ea.value).split(":")[0] == str(eb.value).split(":")[0]
        assert ea.value.residual == pytest.approx(eb.value.residual, rel=1e-9)


def test_fallback_without_compiler_warns_once_and_agrees(monkeypatch, cache):
    monkeypatch.setattr(toolchain, "_warned", False)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        vm = CompiledKinematics(Geometry.paper(), compiler=None, cache_dir=cache)
        vm2 = CompiledKinematics(Geometry.paper(), compiler=None, cache_dir=cache)
    msgs = [w for w in rec if issubclass(w.category, CompiledFallbackWarning)]
    assert len(msgs) == 1 and "no C compiler" in str(msgs[0].message)
    assert vm.backend == vm2.backend == "casadi" and vm.library_path is None
    a, b = np.array([0.0, 2.0]), np.array([0.0, 0.4])
    np.testing.assert_array_equal(vm.inverse(a, b), Mechanism().inverse(a, b))
    with pytest.raises(WorkspaceError):
        vm.inverse(0.0, np.radians(80))
    assert vm.forward(vm.inverse(2.0, 0.4)).beta == pytest.approx(0.4, abs=1e-10)


def test_fallback_when_the_compiler_fails(monkeypatch, tmp_path):
    monkeypatch.setattr(toolchain, "_warned", False)
    false = "/bin/false" if os.path.exists("/bin/false") else sys.executable
    with pytest.warns(CompiledFallbackWarning, match="could not build"):
        ck = CompiledKinematics(Geometry.paper(), compiler=false, cache_dir=tmp_path)
    assert ck.backend == "casadi"
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]  # nothing half-built left behind


def test_env_disables_compiler(monkeypatch):
    monkeypatch.setenv("THRUSTVEC_CC", "none")
    assert find_compiler() is None


@needs_cc
def test_cache_reused_and_concurrent_builds(tmp_path):
    """Two processes building into one empty cache: both succeed, one library, no debris."""
    code = ("import sys; from thrustvec_opt import Geometry;"
            "from thrustvec_opt.kinematics.compiled import CompiledKinematics;"
            "ck = CompiledKinematics(Geometry.table1(), cache_dir=sys.argv[1]);"
            "assert ck.backend == 'c', ck.backend;"
            "print(ck.library_path, ck.inverse(0.3, 0.2, check_range=False).tolist())")
    procs = [subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    lines = {o[0].strip() for o in outs}
    assert len(lines) == 1  # same path, same numbers
    files = sorted(p.name for p in tmp_path.rglob("*") if p.is_file())
    assert len(files) == 1 and files[0].endswith(".so")
    lib = next(tmp_path.rglob("*.so"))
    mtime = lib.stat().st_mtime_ns
    ck = CompiledKinematics(Geometry.table1(), cache_dir=tmp_path)
    assert ck.library_path == lib and lib.stat().st_mtime_ns == mtime  # reused, not rebuilt
    # Another geometry gets its own library.
    CompiledKinematics(UNEVEN, cache_dir=tmp_path)
    assert len(list(tmp_path.rglob("*.so"))) == 2


@needs_cc
def test_stroke_range_errors_like_mechanism(ck):
    mech = ck.mechanism
    a = np.linspace(0, 2 * np.pi, 40)
    b = np.full(40, np.radians(50.0))  # closes, but needs more stroke than the range allows
    err = _same_error(lambda: ck.inverse(a, b), lambda: mech.inverse(a, b))
    assert err.branch.startswith("stroke_")
    # a bar that cannot close anywhere in the batch wins over a range error, as in Mechanism
    b2 = b.copy()
    b2[30] = np.radians(80.0)
    err = _same_error(lambda: ck.inverse(a, b2), lambda: mech.inverse(a, b2))
    assert err.index == 30 and err.branch.startswith("bar")
    u = np.stack([np.cos(a) * np.sin(b), np.sin(a) * np.sin(b)], axis=-1)
    _same_error(lambda: ck.inverse_chart(u), lambda: mech.inverse_chart(u))
    np.testing.assert_array_equal(ck.inverse(a, b, check_range=False), mech.inverse(a, b, check_range=False))


def _fk_verdict(fn):
    try:
        fn()
    except WorkspaceError:
        return "unreachable"
    except ConvergenceError:
        return "not converged"
    return "ok"


@needs_cc
def test_unreachable_strokes_classified_alike_by_both_backends_alone_and_in_batch(ck):
    mech = ck.mechanism
    g = np.linspace(-0.1, 0.1, 9)
    grid = np.array([(a, b) for a in g for b in g])
    alone = {be: [_fk_verdict(lambda p=p, be=be: mech.forward(p, backend=be)) for p in grid] for be in ("casadi", "c")}
    assert alone["casadi"] == alone["c"]
    verdicts = np.array(alone["c"])
    # strokes in range are either solved or unreachable: the budget is no verdict on them
    assert set(verdicts) == {"ok", "unreachable"}
    ok = grid[verdicts == "ok"]
    bad = grid[verdicts == "unreachable"]
    # the solved ones really give the strokes back (IK of the FK answer)
    res = mech.forward(ok, backend="casadi")
    np.testing.assert_allclose(mech.inverse_chart(res.chart, check_range=False), ok, rtol=0, atol=1e-12)
    # in a batch (the C path of "auto" from COMPILED_FK_MIN points): same verdicts, first bad index
    big = np.concatenate([np.tile(ok, (1000 // len(ok) + 1, 1)), bad[:1], ok[:3]])
    for be in ("casadi", "c", "auto"):
        with pytest.raises(WorkspaceError) as info:
            mech.forward(big, backend=be)
        assert info.value.index == len(big) - 4 and info.value.branch == "reachable set"


def test_issue_strokes_50_minus_50_are_unreachable_not_unconverged():
    mech = Mechanism(Geometry.paper())
    target = np.array([0.05, -0.05])
    for be in ("casadi",) + (("c",) if CC else ()):
        with pytest.raises(WorkspaceError, match="not reachable"):
            mech.forward(target, backend=be)
        # a larger budget does not change the verdict
        with pytest.raises(WorkspaceError):
            mech.forward(target, backend=be, max_iter=500)
    # independent check: the closest stroke pair of any closing attitude on the home side of the
    # direct-kinematic singularities (dense IK sampling of the chart disc, no Newton) is far
    # away (15 mm in the max norm); only beyond a singularity, in another assembly, are they near
    r, t = np.meshgrid(np.linspace(0, 0.999, 400), np.linspace(0, 2 * np.pi, 721))
    u = np.stack([r * np.cos(t), r * np.sin(t)], axis=-1).reshape(-1, 2)
    u = u[np.all(np.asarray(mech.functions.ik_chart(u.T)[1]) >= 0, axis=0)]
    u = u[ForwardSolver(mech.geometry, mech.functions).home_side(u)]
    d = mech.inverse_chart(u, check_range=False)
    assert np.min(np.max(np.abs(d - target), axis=1)) > 0.01
