"""docs/dynamics.md quotes the measured figures of the dynamics checks (issue 16).

The block ``dynamics-checks`` is written by ``python tests/test_dynamics_docs.py --write``; this
test measures again and checks every quoted bound holds (measured <= quoted) and is not stale
(quoted <= 10 x measured), and the quoted peak and share within 5 %.
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "dynamics.md"
MARKER = "dynamics-checks"


def _up(x: float) -> str:
    """x rounded up to one significant digit, as text."""
    e = math.floor(math.log10(x))
    m = math.ceil(x / 10**e - 1e-12)
    if m == 10:
        m, e = 1, e + 1
    return f"{m}e{e}"


def measure() -> dict:
    from dynamics_reference import lagrange_errors, mujoco_dynamic, mujoco_static

    lag = lagrange_errors(range(8))
    err, peak, share, _ = mujoco_dynamic(1.0)
    err7, _, _, _ = mujoco_dynamic(0.7)
    return {
        "lagrange": max(lag),
        "mujoco": err,
        "mujoco_ff07": err7,
        "peak": peak,
        "share": share,
        "static": mujoco_static(),
    }


def render(m: dict) -> str:
    return "\n".join(
        [
            f"- Lagrange's equations from the energies, 8 random states of the full model: largest "
            f"|f - f_Lagrange| / max |f_Lagrange| <= {_up(m['lagrange'])} (issue: 1e-6).",
            f"- MuJoCo replay of a planned great-circle slew (peak force {m['peak']:.3g} N, of which the motion "
            f"makes {100 * m['share']:.3g} %): max |f_MuJoCo - f| / peak <= {_up(m['mujoco'])} with the inverse "
            f"dynamics as feed-forward, <= {_up(m['mujoco_ff07'])} with 0.7 of it (issue: 0.02).",
            f"- MuJoCo static hold (table1 geometry, 50 N thrust, gravity and buoyancy of a pitched and rolled "
            f"vehicle): max |f_MuJoCo - f| / max |f| <= {_up(m['static'])} (issue: 0.005).",
        ]
    )


def _quoted(block: str) -> list[float]:
    return [float(x) for x in re.findall(r"<= (\d+e-?\d+)", block)]


def test_docs_quote_the_measured_figures():
    pytest.importorskip("mujoco")
    from thrustvec_opt.util.docblocks import read_block

    m = measure()
    block = read_block(DOC, MARKER)
    q = _quoted(block)
    measured = [m["lagrange"], m["mujoco"], m["mujoco_ff07"], m["static"]]
    assert len(q) == len(measured), block
    for quoted, value in zip(q, measured):
        assert value <= quoted <= 10 * value, (quoted, value)
    peak = float(re.search(r"peak force ([\d.]+) N", block).group(1))
    share = float(re.search(r"makes ([\d.]+) %", block).group(1))
    assert peak == pytest.approx(m["peak"], rel=0.05)
    assert share == pytest.approx(100 * m["share"], rel=0.05)
    assert m["lagrange"] <= 1e-6 and m["mujoco"] <= 0.02 and m["static"] <= 0.005


if __name__ == "__main__":  # pragma: no cover - regenerates the block
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from thrustvec_opt.util.docblocks import update_blocks

    if "--write" in sys.argv:
        body = render(measure())
        update_blocks({("docs/dynamics.md", MARKER): body}, DOC.parents[1])
        print(body)
