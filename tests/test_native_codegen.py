"""The generated C99 kinematics, compiled with the system C compiler, against the Python model."""
from __future__ import annotations

import ctypes
import os
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thrustvec_opt import ConvergenceError, Geometry, Mechanism, WorkspaceError
from thrustvec_opt.native.codegen import generate_c

CC = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler (cc/gcc/clang, or $CC) on this machine")

OK, ERR_INPUT, ERR_UNREACHABLE, ERR_STROKE_RANGE, ERR_NOT_CONVERGED, ERR_GUESS, ERR_OTHER_BRANCH = range(7)
# Agreement criterion: relative 1e-12, with strokes near zero compared on the 1 mm scale
# (a relative error of a value that crosses zero at home is meaningless).
REL = 1e-12

D2 = ctypes.c_double * 2
D3 = ctypes.c_double * 3
D22 = (ctypes.c_double * 2) * 2


class FkResult(ctypes.Structure):
    _fields_ = [("u", ctypes.c_double * 2), ("alpha", ctypes.c_double), ("beta", ctypes.c_double),
                ("residual", ctypes.c_double), ("iterations", ctypes.c_int), ("converged", ctypes.c_int)]


class CLib:
    """ctypes view of one compiled copy of the generated code."""

    def __init__(self, path, prefix):
        lib = ctypes.CDLL(str(path))
        self.lib = lib
        dbl = ctypes.c_double
        self._ik_euler = getattr(lib, f"{prefix}_ik_euler")
        self._ik_euler.argtypes = [dbl, dbl, D2, D3]
        self._ik_chart = getattr(lib, f"{prefix}_ik_chart")
        self._ik_chart.argtypes = [D2, D2, D3]
        self._jac_euler = getattr(lib, f"{prefix}_jacobian_euler")
        self._jac_euler.argtypes = [dbl, dbl, D22]
        self._jac_chart = getattr(lib, f"{prefix}_jacobian_chart")
        self._jac_chart.argtypes = [D2, D22]
        self._fk = getattr(lib, f"{prefix}_fk")
        self._fk.argtypes = [dbl, dbl, ctypes.c_void_p, dbl, ctypes.c_int, ctypes.POINTER(FkResult)]

    def ik_euler(self, a, b):
        d, m = D2(), D3()
        rc = self._ik_euler(a, b, d, m)
        return rc, np.array(d[:]), np.array(m[:])

    def ik_chart(self, u):
        d, m = D2(), D3()
        rc = self._ik_chart(D2(*u), d, m)
        return rc, np.array(d[:]), np.array(m[:])

    def jac_euler(self, a, b):
        J = D22()
        rc = self._jac_euler(a, b, J)
        return rc, np.array([J[0][:], J[1][:]])

    def jac_chart(self, u):
        J = D22()
        rc = self._jac_chart(D2(*u), J)
        return rc, np.array([J[0][:], J[1][:]])

    def fk(self, d2, d3, guess=None, tol=1e-13, max_iter=60):
        res = FkResult()
        g = None if guess is None else ctypes.cast(D2(*guess), ctypes.c_void_p)
        rc = self._fk(d2, d3, g, tol, max_iter, ctypes.byref(res))
        return rc, res


WARN = ["-std=c99", "-Wall", "-pedantic"]


def _build(tmp_path_factory, geometry, prefix):
    out = tmp_path_factory.mktemp(f"cg_{prefix}")
    paths = generate_c(geometry, out, prefix=prefix)
    lib = out / f"lib{prefix}.so"
    # The hand-written wrapper must be warning-free; CasADi's kernels leave parameters unused.
    subprocess.run([CC, *WARN, "-Wextra", "-Werror", "-O2", "-fPIC", "-c", str(out / f"{prefix}.c"),
                    "-o", str(out / f"{prefix}.o")], check=True, capture_output=True, text=True)
    subprocess.run([CC, *WARN, "-Werror", "-O2", "-fPIC", "-c", str(out / f"{prefix}_kin.c"),
                    "-o", str(out / f"{prefix}_kin.o")], check=True, capture_output=True, text=True)
    subprocess.run([CC, "-shared", "-o", str(lib), str(out / f"{prefix}.o"), str(out / f"{prefix}_kin.o"), "-lm"],
                   check=True, capture_output=True, text=True)
    return out, paths, CLib(lib, prefix)


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    geom = Geometry.paper()
    out, paths, lib = _build(tmp_path_factory, geom, "thrustvec")
    return geom, Mechanism(geom), lib, out, paths


@pytest.fixture(scope="module")
def uneven(tmp_path_factory):
    """Three different bar lengths and a narrower stroke range, under another prefix."""
    geom = Geometry(l1=0.150, l2=0.135, l3=0.145, r=0.07, R=0.15, stroke_min=-0.06, stroke_max=0.07)
    out, paths, lib = _build(tmp_path_factory, geom, "tvx")
    return geom, Mechanism(geom), lib, out, paths


def _close(c, p, scale=1e-3):
    return np.all(np.abs(c - p) <= REL * np.maximum(np.abs(p), scale))


def _fk_allowance(mech, u, tol=1e-13):
    sigma_min = np.linalg.svd(mech.jacobian_chart(u), compute_uv=False)[-1]
    return np.maximum(REL * np.maximum(np.abs(u), 1e-3), 2 * tol / sigma_min)


def _boundary_beta(mech, alpha):
    """Largest beta [rad] along alpha with every bar closed, by bisection on the margins."""
    lo, hi = 0.0, np.pi / 2 - 1e-9
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if mech.is_reachable(alpha, mid):
            lo = mid
        else:
            hi = mid
    return lo


def _attitudes(mech, rng, n=300):
    """Random reachable attitudes, beta = 0 at several alphas, and points just inside the boundary."""
    alpha = rng.uniform(0, 2 * np.pi, n)
    beta = rng.uniform(0, np.radians(60), n)
    keep = mech.is_reachable(alpha, beta)
    a_list = list(alpha[keep]) + [0.0, 1.0, 2.5, 4.0]
    b_list = list(beta[keep]) + [0.0, 0.0, 0.0, 0.0]
    for a in np.linspace(0, 2 * np.pi, 12, endpoint=False):
        bb = _boundary_beta(mech, a)
        a_list += [a, a]
        b_list += [bb * (1 - 1e-9), bb * (1 - 1e-6)]
    return np.array(a_list), np.array(b_list)


@pytest.mark.parametrize("which", ["paper", "uneven"])
def test_ik_and_jacobians_match_python(which, request):
    geom, mech, lib, _, _ = request.getfixturevalue(which)
    rng = np.random.default_rng(1)
    alpha, beta = _attitudes(mech, rng)
    d_py = mech.inverse(alpha, beta, check_range=False)
    m_py = mech.margins(alpha, beta)
    J_py = mech.jacobian(alpha, beta)
    u = np.stack([np.cos(alpha) * np.sin(beta), np.sin(alpha) * np.sin(beta)], axis=-1)
    dc_py = mech.inverse_chart(u, check_range=False)
    Jc_py = mech.jacobian_chart(u)
    in_range = np.all((d_py >= geom.stroke_min) & (d_py <= geom.stroke_max), axis=1)
    assert in_range.any() and (~in_range).any()  # both outcomes are exercised
    for i in range(alpha.size):
        expected = OK if in_range[i] else ERR_STROKE_RANGE
        rc, d, m = lib.ik_euler(alpha[i], beta[i])
        assert rc == expected
        assert _close(d, d_py[i]), (alpha[i], beta[i], d, d_py[i])
        assert _close(m, m_py[i], scale=1e-6)
        rc, J = lib.jac_euler(alpha[i], beta[i])
        assert rc == OK and _close(J, J_py[i], scale=1e-3)
        rc, d, m = lib.ik_chart(u[i])
        assert rc == expected and _close(d, dc_py[i])
        rc, J = lib.jac_chart(u[i])
        assert rc == OK and _close(J, Jc_py[i], scale=1e-3)


def test_home_pose_is_zero_stroke_and_smooth_in_chart(paper):
    geom, mech, lib, _, _ = paper
    rc, d, _ = lib.ik_chart((0.0, 0.0))
    assert rc == OK and np.all(np.abs(d) <= 1e-15)  # the paper's convention: d = 0 at home
    # Chart Jacobian at home vs a central difference of the C IK itself (independent of CasADi's AD).
    rc, J = lib.jac_chart((0.0, 0.0))
    h = 1e-6
    fd = np.column_stack([(lib.ik_chart(e * h)[1] - lib.ik_chart(-e * h)[1]) / (2 * h) for e in np.eye(2)])
    assert rc == OK and np.allclose(J, fd, rtol=1e-7, atol=1e-9)


def test_unreachable_and_bad_attitudes_return_codes(paper):
    geom, mech, lib, _, _ = paper
    a, b = 0.3, np.radians(80)
    with pytest.raises(WorkspaceError):
        mech.inverse(a, b, check_range=False)
    rc, _, m = lib.ik_euler(a, b)
    assert rc == ERR_UNREACHABLE
    assert np.any(m < 0) and _close(m, mech.margins(a, b), scale=1e-6)
    assert lib.jac_euler(a, b)[0] == ERR_UNREACHABLE
    u = (np.cos(a) * np.sin(b), np.sin(a) * np.sin(b))
    assert lib.ik_chart(u)[0] == ERR_UNREACHABLE
    assert lib.jac_chart(u)[0] == ERR_UNREACHABLE
    for bad in [(np.nan, 0.1), (0.1, np.inf), (0.0, np.pi / 2), (0.0, -2.0)]:
        assert lib.ik_euler(*bad)[0] == ERR_INPUT
        assert lib.jac_euler(*bad)[0] == ERR_INPUT
    for bad in [(1.0, 0.0), (0.8, 0.7), (np.nan, 0.0)]:
        assert lib.ik_chart(bad)[0] == ERR_INPUT


@pytest.mark.parametrize("which", ["paper", "uneven"])
def test_forward_kinematics_matches_python_and_round_trips(which, request):
    geom, mech, lib, _, _ = request.getfixturevalue(which)
    rng = np.random.default_rng(2)
    alpha, beta = _attitudes(mech, rng, n=200)
    d = mech.inverse(alpha, beta, check_range=False)
    inside = np.all((d >= geom.stroke_min) & (d <= geom.stroke_max), axis=1)
    alpha, beta, d = alpha[inside], beta[inside], d[inside]
    u_true = np.stack([np.cos(alpha) * np.sin(beta), np.sin(alpha) * np.sin(beta)], axis=-1)
    py = mech.forward(d)
    n_stalled = 0
    for i in range(d.shape[0]):
        rc, res = lib.fk(d[i, 0], d[i, 1])
        u = np.array(res.u[:])
        if rc == ERR_OTHER_BRANCH:
            # Newton from home solved the equations beyond a direct-kinematic singularity (det of
            # the Jacobian flips sign there); C flags it, Mechanism.forward's multistart returns
            # the home-side solution instead. Only outside the paper's workspace.
            assert beta[i] > np.radians(36.6) and res.converged == 0 and res.residual <= 1e-13
            det_c = np.linalg.det(mech.jacobian_chart(u))
            det_py = np.linalg.det(mech.jacobian_chart(py.chart[i]))
            det_home = np.linalg.det(mech.jacobian_chart(np.zeros(2)))
            assert det_c * det_home < 0 < det_py * det_home
            continue
        assert rc == OK and res.converged == 1 and res.residual <= 1e-13, (i, rc, res.residual)
        # Same root as Mechanism.forward: to 1e-12 relative, or, where the Jacobian is badly
        # conditioned, to what the stroke tolerance determines (two points with strokes within
        # tol of the target can be 2 tol / sigma_min apart).
        assert np.all(np.abs(u - py.chart[i]) <= _fk_allowance(mech, py.chart[i]))
        # The root reproduces the strokes (a second, independent check through the C IK).
        rc_ik, d_back, _ = lib.ik_chart(u)
        assert rc_ik == OK and np.max(np.abs(d_back - d[i])) <= 1e-13
        # Inside the paper's workspace (beta <= 36.6 deg) the root from home is the attitude the
        # strokes came from; near the reach boundary a stroke pair has other solutions, and
        # Newton from home may land on one of them (it does, like Mechanism.forward).
        if beta[i] <= np.radians(36.6):
            assert np.max(np.abs(u - u_true[i])) <= 1e-10
            if beta[i] > 1e-6:
                assert abs(np.angle(np.exp(1j * (res.alpha - alpha[i])))) <= 1e-8 / np.sin(beta[i])
            assert abs(res.beta - beta[i]) <= 1e-9
        # Warm start from a nearby attitude (streaming use): same outcome as Mechanism.forward.
        guess = u_true[i] * (1 - 1e-4)
        rc_w, res_w = lib.fk(d[i, 0], d[i, 1], guess=guess)
        try:
            py_w = mech.forward(d[i], guess=guess)
        except ConvergenceError as exc:
            assert rc_w == ERR_NOT_CONVERGED and res_w.converged == 0
            assert np.isclose(res_w.residual, exc.residual, rtol=1e-6, atol=1e-15)
            n_stalled += 1
            continue
        if rc_w == ERR_OTHER_BRANCH:
            # the attitude itself lies beyond a direct-kinematic singularity (outside the paper's
            # workspace): C refuses it, Python returns the home-side solution of the same strokes
            det_home = np.linalg.det(mech.jacobian_chart(np.zeros(2)))
            assert np.linalg.det(mech.jacobian_chart(np.array(res_w.u[:]))) * det_home < 0
            assert np.linalg.det(mech.jacobian_chart(py_w.chart)) * det_home > 0
            assert beta[i] > np.radians(36.6)
            continue
        assert rc_w == OK and res_w.converged == 1
        assert np.all(np.abs(np.array(res_w.u[:]) - py_w.chart) <= _fk_allowance(mech, py_w.chart))
        if beta[i] <= np.radians(36.6):
            assert np.max(np.abs(np.array(res_w.u[:]) - u_true[i])) <= 1e-10
    # Only starts within 1e-6 of the reach boundary, where the Jacobian blows up, may stall.
    assert n_stalled <= 24


def test_forward_flags_unreachable_and_bad_strokes(paper):
    geom, mech, lib, _, _ = paper
    # Inside the stroke range but no attitude gives them (one slider far up, the other far down).
    d2, d3 = 0.09, -0.09
    with pytest.raises(WorkspaceError):
        mech.forward(d2, d3)
    rc, res = lib.fk(d2, d3)
    assert rc == ERR_UNREACHABLE and res.converged == 0 and res.residual > 1e-7
    # The reported iterate is a reachable attitude whose strokes are res.residual away.
    rc_ik, d_last, _ = lib.ik_chart(res.u[:])
    assert rc_ik == OK
    assert np.isclose(np.max(np.abs(d_last - [d2, d3])), res.residual, rtol=1e-12)
    rc, res = lib.fk(geom.stroke_max * 1.01, 0.0)
    assert rc == ERR_STROKE_RANGE and res.converged == 0
    assert lib.fk(np.nan, 0.0)[0] == ERR_INPUT
    assert lib.fk(0.0, 0.0, tol=-1.0)[0] == ERR_INPUT
    assert lib.fk(0.01, 0.0, guess=(0.99, 0.1))[0] == ERR_GUESS
    # A budget of one iteration cannot reach 1e-13 from home for a large tilt.
    d = mech.inverse(1.0, np.radians(30), check_range=False)
    rc, res = lib.fk(d[0], d[1], max_iter=1)
    assert rc == ERR_NOT_CONVERGED and res.converged == 0 and res.iterations == 1
    # Unlike Mechanism.forward, which calls any non-converged residual > 1e-7 m unreachable,
    # the C code says unreachable only when Newton stalled: a short budget is not a verdict.
    assert res.residual > 1e-7
    rc, res = lib.fk(d[0], d[1], max_iter=6)
    assert rc == OK and res.iterations <= 6


def test_files_header_and_no_mutable_globals(paper, tmp_path):
    geom, mech, lib, out, paths = paper
    assert sorted(p.name for p in paths) == ["thrustvec.c", "thrustvec.h", "thrustvec_kin.c", "thrustvec_kin.h"]
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    header = (out / "thrustvec.h").read_text()
    assert "malloc" not in "".join(p.read_text() for p in paths)
    assert f"#define THRUSTVEC_R_PLATFORM {geom.r!r}" in header
    # The header stands alone, as C99 and as C++.
    src = tmp_path / "use.c"
    src.write_text('#include "thrustvec.h"\nint main(void) { thrustvec_fk_result r; (void)r; return THRUSTVEC_OK; }\n')
    subprocess.run([CC, *WARN, "-Werror", "-I", str(out), "-c", str(src), "-o", str(tmp_path / "use.o")], check=True)
    # No writable file-scope data: every symbol of the objects is code or read-only data.
    nm = shutil.which("nm")
    if nm:
        for obj in ("thrustvec.o", "thrustvec_kin.o"):
            syms = subprocess.run([nm, str(out / obj)], check=True, capture_output=True, text=True).stdout
            kinds = {line.split()[-2] for line in syms.splitlines() if len(line.split()) >= 2}
            assert not kinds & set("DdBbCGgSs"), (obj, syms)


def test_standalone_driver_program(paper, tmp_path):
    """What a firmware engineer would write: IK then FK of the strokes, no Python involved."""
    geom, mech, lib, out, _ = paper
    drv = tmp_path / "drv.c"
    drv.write_text(r"""
#include <stdio.h>
#include "thrustvec.h"
int main(void) {
    double d[2]; thrustvec_fk_result r;
    if (thrustvec_ik_euler(2.2253, 0.638, d, 0) != THRUSTVEC_OK) return 1;
    if (thrustvec_fk(d[0], d[1], 0, THRUSTVEC_FK_TOL, THRUSTVEC_FK_MAX_ITER, &r) != THRUSTVEC_OK) return 2;
    printf("%.17g %.17g %.17g %.17g %d\n", d[0], d[1], r.alpha, r.beta, r.iterations);
    return 0;
}
""")
    exe = tmp_path / "drv"
    subprocess.run([CC, *WARN, "-O2", "-I", str(out), str(drv), str(out / "thrustvec.c"), str(out / "thrustvec_kin.c"),
                    "-o", str(exe), "-lm"], check=True, capture_output=True)
    vals = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    d2, d3, a, b = map(float, vals[:4])
    assert _close(np.array([d2, d3]), mech.inverse(2.2253, 0.638, check_range=False))
    assert abs(a - 2.2253) < 1e-10 and abs(b - 0.638) < 1e-10


def test_bad_prefix_and_geometry_rejected(tmp_path):
    with pytest.raises(ValueError, match="prefix"):
        generate_c(Geometry.paper(), tmp_path, prefix="1bad-name")
    with pytest.raises(TypeError):
        generate_c({"l1": 0.14}, tmp_path)


def test_cli_codegen(tmp_path, capsys):
    from thrustvec_opt.cli import main

    assert main(["codegen", "--out", str(tmp_path / "c"), "--geometry", "table1", "--stroke-max", "80",
                 "--prefix", "tv1"]) == 0
    header = (tmp_path / "c" / "tv1.h").read_text()
    assert "#define TV1_STROKE_MAX 0.08" in header and "#define TV1_R_PLATFORM 0.06841" in header
    capsys.readouterr()
    assert main(["codegen", "--out", str(tmp_path / "d"), "--prefix", "9x"]) == 2
    assert "prefix" in capsys.readouterr().err


@pytest.mark.parametrize("prefix", ["_", "_x", "x_", "a__b", "1a", "", "a" * 32, "a-b"])
def test_a_prefix_casadi_would_refuse_is_a_one_line_error(prefix, tmp_path, capsys):
    # issue 24, item 8: "_", "_x", "x_", "a__b" passed the documented rule and then failed in
    # CasADi's Function::check_name with a traceback
    from thrustvec_opt.cli import main

    assert main(["codegen", "--out", str(tmp_path / "c"), "--prefix", prefix]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "C prefix" in err and "Traceback" not in err
    assert not (tmp_path / "c").exists()


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet="ab_1Z", min_size=1, max_size=33))
def test_every_prefix_the_rule_accepts_makes_names_casadi_accepts(prefix):
    import casadi as ca

    from thrustvec_opt.errors import InputError
    from thrustvec_opt.native import codegen

    try:
        codegen._check_prefix(prefix)
    except InputError:
        return
    made = [f"{prefix}_cg_{k}" for k in codegen._KERNELS] + [f"{prefix}_kin"]
    assert all(ca.Function.check_name(n) for n in made) and len(prefix) <= 31
