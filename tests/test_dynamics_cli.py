"""Force maps, motor torque and ``thrustvec forces`` (issue 16)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from thrustvec_opt import Geometry, Mechanism
from thrustvec_opt.cli import main
from thrustvec_opt.dynamics.inverse import (
    Payload,
    PropellerLoad,
    actuator_forces_chart,
    dynamic_force_map,
    motor_torque,
    vehicle_gravity,
)
from thrustvec_opt.errors import InputError
from thrustvec_opt.model import attitude
from thrustvec_opt.model.drive import AxisDrive, DriveTrain


def test_dynamic_force_map_is_the_worst_case_over_acceleration_directions():
    g = Geometry.paper()
    payload, load = Payload(mass=0.8), PropellerLoad(thrust=20.0, torque=0.2)
    grav = vehicle_gravity(0.1, 0.0)
    acc = 300.0
    fm = dynamic_force_map(g, payload, load, angular_acceleration=acc, n_alpha=6, n_beta=3, gravity=grav)
    mech = Mechanism(g)
    for i, j in [(1, 2), (2, 5), (0, 0)]:
        u = attitude.euler_to_chart(fm.alpha[i, j], fm.beta[i, j])
        nz = math.sqrt(1 - u @ u)
        N = np.array([[1, 0], [0, 1], [-u[0] / nz, -u[1] / nz]])
        best = np.zeros(2)
        for phi in np.linspace(0, 2 * np.pi, 721):
            # u_ddot with |n_ddot| = acc in direction phi of the tangent plane
            udd = np.linalg.lstsq(
                N, np.array([np.cos(phi), np.sin(phi), 0.0]) @ _tangent(N).T * acc, rcond=None
            )[0]
            f = actuator_forces_chart(mech, payload, load, u, (0.0, 0.0), udd, gravity=grav)[0]
            best = np.maximum(best, np.abs(f))
        np.testing.assert_array_less(best, fm.worst[i, j] * (1 + 1e-9))
        np.testing.assert_allclose(best, fm.worst[i, j], rtol=1e-4)
    assert fm.max_abs == pytest.approx(fm.worst.max())
    np.testing.assert_allclose(
        fm.static,
        actuator_forces_chart(
            mech, payload, load, attitude.euler_to_chart(fm.alpha.ravel(), fm.beta.ravel()), gravity=grav
        ).reshape(fm.static.shape),
    )


def _tangent(N):
    """Orthonormal basis [3, 3] whose first two columns span the columns of N."""
    q, _ = np.linalg.qr(np.column_stack([N, np.cross(N[:, 0], N[:, 1])]))
    return q


def test_motor_torque_balances_power_through_the_efficiency():
    rng = np.random.default_rng(0)
    f = rng.normal(size=(50, 2)) * 20
    v = rng.normal(size=(50, 2)) * 0.05
    for kind in ("rack", "screw"):
        ax = AxisDrive(kind=kind, pitch_radius=0.012, lead=0.004, gear_ratio=3.0, direction=-1)
        drive = DriveTrain(ax, ax)
        tau = motor_torque(f, v, drive, efficiency=0.8)
        omega = v * ax.counts_per_metre / ax.counts_per_rev * 2 * math.pi  # motor rad/s, signed
        p_load = f * v
        p_motor = tau * omega
        # motoring: the motor supplies the load power / eta; braking: it receives eta times it
        np.testing.assert_allclose(p_motor, np.where(p_load >= 0, p_load / 0.8, p_load * 0.8), rtol=1e-12)
    with pytest.raises(InputError, match="efficiency"):
        motor_torque(f, v, DriveTrain(), efficiency=1.5)


def test_forces_cli_manoeuvre_and_map(capsys):
    import json

    assert main(["forces", "--slew", "0", "10", "120", "30", "--drive", "screw", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mode"] == "manoeuvre" and len(out["force_N"]["peak"]) == 2
    assert all(p >= r > 0 for p, r in zip(out["force_N"]["peak"], out["force_N"]["rms"]))
    assert "motor_torque_N_m" in out
    assert main(["forces", "--map", "--grid", "12", "3", "--thrust", "50", "--json"]) == 0
    m0 = json.loads(capsys.readouterr().out)
    assert (
        main(
            [
                "forces",
                "--map",
                "--grid",
                "12",
                "3",
                "--thrust",
                "50",
                "--angular-acceleration",
                "5000",
                "--json",
            ]
        )
        == 0
    )
    m1 = json.loads(capsys.readouterr().out)
    assert m1["max_abs_force_N"] > m0["max_abs_force_N"] >= m0["max_abs_static_force_N"] - 1e-9


def test_forces_cli_reproduces_the_statics_maxima_and_writes_the_figure(tmp_path, capsys):
    # a massless payload is the statics: 73.15 N on the paper geometry for 50 N (issue 9's figure,
    # from the old statics script), and the figure of docs/beyond_paper.md
    png = tmp_path / "forces.png"
    massless = [
        "--mass",
        "0",
        "--inertia",
        "0",
        "0",
        "--bar-mass",
        "0",
        "--carriage-mass",
        "0",
        "--coulomb",
        "0",
        "--viscous",
        "0",
        "--volume",
        "0",
    ]
    assert (
        main(
            [
                "forces",
                "--map",
                "--thrust",
                "50",
                "--grid",
                "361",
                "38",
                *massless,
                "--figure",
                str(png),
                "--json",
            ]
        )
        == 0
    )
    import json

    out = json.loads(capsys.readouterr().out)
    assert f"{out['max_abs_force_N']:.2f}" == "73.15" and out["at"]["slider"] == 2  # docs: 73.2 N
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv, message",
    [
        (["forces"], "give a manoeuvre"),
        (["forces", "--map", "--to", "10", "20"], "--map replaces"),
        (["forces", "--map", "--rpm", "1500"], "--rpm needs --diameter"),
        (["forces", "--map", "--mass", "-1"], "Payload.mass"),
        (["forces", "--map", "--thrust", "nan"], "--thrust must be finite"),
        (["forces", "--to", "10", "20", "--figure", "x.png"], "--figure applies to --map only"),
    ],
)
def test_forces_cli_bad_input_is_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
