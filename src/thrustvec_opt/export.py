"""Export of planned setpoints to the actuators: CSV, JSON and NumPy ``.npz`` (SI units).

Export refuses any trajectory whose samples violate a limit (stroke range, velocity,
acceleration, jerk), naming the first offending sample and limit; every file is written
atomically; :func:`read_setpoints` reads each format back bit for bit.

A :class:`DriveTrain` turns strokes into motor units: for each axis a rack-and-pinion (pitch
radius) or a lead screw (lead), a gear ratio, encoder counts (or steps) per motor revolution,
a direction and a zero offset.
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import os
from dataclasses import asdict, dataclass, field

import numpy as np

from . import __version__
from .errors import ThrustvecError
from .fileio import atomic_write, atomic_write_csv
from .geometry import Geometry

__all__ = ["AxisDrive", "DriveTrain", "Setpoints", "ExportError", "check_setpoints", "export_setpoints",
           "read_setpoints", "FORMATS"]

#: Supported export formats (by file suffix).
FORMATS = (".csv", ".json", ".npz")
AXES = ("d2", "d3")
#: Relative slack on limit checks: ruckig's own profiles meet limits to ~1e-12 relative.
LIMIT_RTOL = 1e-9


class ExportError(ThrustvecError, ValueError):
    """A trajectory cannot be exported (names the sample, the quantity and the limit)."""

    def __init__(self, message: str, *, sample: int | None = None, limit: str | None = None):
        super().__init__(message)
        self.sample = sample
        self.limit = limit


@dataclass(frozen=True)
class AxisDrive:
    """Drive train of one slider.

    Parameters
    ----------
    kind : ``"rack"`` or ``"screw"``
    pitch_radius : float
        Pinion pitch radius [m] (``kind="rack"``): one pinion turn moves 2 pi r.
    lead : float
        Screw lead [m per screw turn] (``kind="screw"``).
    gear_ratio : float
        Motor turns per pinion/screw turn (> 0).
    counts_per_rev : float
        Encoder counts or motor steps per motor turn (> 0).
    direction : int
        +1 if positive counts move the slider towards positive stroke (-z), else -1.
    zero_offset : float
        Motor position [counts] at stroke 0 (the home pose).
    """

    kind: str = "rack"
    pitch_radius: float = 0.010
    lead: float = 0.002
    gear_ratio: float = 1.0
    counts_per_rev: float = 4096.0
    direction: int = 1
    zero_offset: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("rack", "screw"):
            raise ExportError(f"AxisDrive.kind must be 'rack' or 'screw', got {self.kind!r}")
        for name in ("pitch_radius", "lead", "gear_ratio", "counts_per_rev"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ExportError(f"AxisDrive.{name} must be a finite number > 0, got {v!r}")
        if self.direction not in (1, -1):
            raise ExportError(f"AxisDrive.direction must be +1 or -1, got {self.direction!r}")
        if not math.isfinite(self.zero_offset):
            raise ExportError(f"AxisDrive.zero_offset must be finite, got {self.zero_offset!r}")

    @property
    def counts_per_metre(self) -> float:
        """Signed motor counts per metre of stroke."""
        travel = 2 * math.pi * self.pitch_radius if self.kind == "rack" else self.lead
        return self.direction * self.gear_ratio * self.counts_per_rev / travel

    def to_motor(self, stroke, velocity, acceleration):
        """(position [counts], velocity [counts/s], acceleration [counts/s^2]) of stroke data [m...]."""
        k = self.counts_per_metre
        return (np.asarray(stroke) * k + self.zero_offset, np.asarray(velocity) * k, np.asarray(acceleration) * k)


@dataclass(frozen=True)
class DriveTrain:
    """The drive trains of sliders 2 and 3."""

    d2: AxisDrive = field(default_factory=AxisDrive)
    d3: AxisDrive = field(default_factory=AxisDrive)

    def to_dict(self) -> dict:
        """JSON-serialisable description."""
        return {"d2": asdict(self.d2), "d3": asdict(self.d3)}

    @classmethod
    def from_dict(cls, data: dict) -> "DriveTrain":
        """Inverse of :meth:`to_dict`."""
        return cls(d2=AxisDrive(**data["d2"]), d3=AxisDrive(**data["d3"]))


@dataclass(frozen=True)
class Setpoints:
    """Sampled actuator setpoints (what an export holds). Arrays: time [N] [s]; strokes,
    velocity, acceleration, jerk [N, 2] in m, m/s, m/s^2, m/s^3; ``metadata`` a dict."""

    time: np.ndarray
    strokes: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    metadata: dict

    @classmethod
    def from_trajectory(cls, trajectory, *, geometry: Geometry | None = None,
                        drive: DriveTrain | None = None) -> "Setpoints":
        """Setpoints of a planner :class:`~thrustvec_opt.planning.Trajectory` with its metadata."""
        geometry = geometry or getattr(trajectory, "geometry", None)
        if geometry is None:
            raise ExportError("the trajectory carries no geometry: pass geometry=...")
        limits = trajectory.limits
        meta = {
            "format": "thrustvec_opt setpoints 1",
            "units": {"time": "s", "strokes": "m", "velocity": "m/s", "acceleration": "m/s^2", "jerk": "m/s^3",
                      "motor_position": "counts", "motor_velocity": "counts/s",
                      "motor_acceleration": "counts/s^2"},
            "rate_hz": float(trajectory.rate),
            "geometry": geometry.to_dict(),
            "limits": {"v_max": list(limits.v_max), "a_max": list(limits.a_max), "j_max": list(limits.j_max)},
            "drive": drive.to_dict() if drive else None,
        }
        return cls(time=np.asarray(trajectory.time, float), strokes=np.asarray(trajectory.strokes, float),
                   velocity=np.asarray(trajectory.velocity, float),
                   acceleration=np.asarray(trajectory.acceleration, float),
                   jerk=np.asarray(trajectory.jerk, float), metadata=meta)

    def columns(self) -> dict:
        """Named columns [N] in export order, motor units included when a drive is set."""
        cols = {"time": self.time}
        for q in ("strokes", "velocity", "acceleration", "jerk"):
            for k, ax in enumerate(AXES):
                cols[f"{q}_{ax}"] = getattr(self, q)[:, k]
        drive = self.metadata.get("drive")
        if drive:
            dt = DriveTrain.from_dict(drive)
            for k, ax in enumerate(AXES):
                pos, vel, acc = getattr(dt, ax).to_motor(self.strokes[:, k], self.velocity[:, k],
                                                         self.acceleration[:, k])
                cols[f"motor_position_{ax}"], cols[f"motor_velocity_{ax}"] = pos, vel
                cols[f"motor_acceleration_{ax}"] = acc
        return cols


def check_setpoints(sp: Setpoints) -> None:
    """Raise :class:`ExportError` at the first sample violating a limit; also checks shapes,
    finiteness and a uniform time grid at the stated rate."""
    n = sp.time.shape[0]
    for q in ("strokes", "velocity", "acceleration", "jerk"):
        arr = getattr(sp, q)
        if arr.shape != (n, 2):
            raise ExportError(f"{q} must have shape ({n}, 2), got {arr.shape}")
        bad = np.flatnonzero(~np.all(np.isfinite(arr), axis=1))
        if bad.size:
            raise ExportError(f"sample {int(bad[0])}: {q} is not finite", sample=int(bad[0]), limit=q)
    if n < 2 or not np.all(np.isfinite(sp.time)):
        raise ExportError("a trajectory needs at least two finite time samples")
    rate = sp.metadata["rate_hz"]
    if np.max(np.abs(np.diff(sp.time) - 1.0 / rate)) > 1e-9 / rate + 1e-12 * sp.time[-1]:
        raise ExportError(f"samples are not on the uniform {rate:g} Hz grid")
    g = sp.metadata["geometry"]
    lim = sp.metadata["limits"]
    checks = []  # (violation amount per sample [N, 2] (> 0 violates), limit description)
    span = max(abs(g["stroke_min"]), abs(g["stroke_max"]))
    checks.append((sp.strokes - g["stroke_max"] - LIMIT_RTOL * span, "stroke_max", g["stroke_max"], "m"))
    checks.append((g["stroke_min"] - sp.strokes - LIMIT_RTOL * span, "stroke_min", g["stroke_min"], "m"))
    for q, name, unit in (("velocity", "v_max", "m/s"), ("acceleration", "a_max", "m/s^2"), ("jerk", "j_max", "m/s^3")):
        limit = np.asarray(lim[name])
        checks.append((np.abs(getattr(sp, q)) - limit * (1 + LIMIT_RTOL), name, limit, unit))
    first = None
    for viol, name, limit, unit in checks:
        hit = np.argwhere(viol > 0)
        if hit.size and (first is None or hit[0, 0] < first[0]):
            first = (int(hit[0, 0]), int(hit[0, 1]), name, limit, unit)
    if first is not None:
        i, k, name, limit, unit = first
        q = {"stroke_max": "strokes", "stroke_min": "strokes", "v_max": "velocity", "a_max": "acceleration",
             "j_max": "jerk"}[name]
        value = getattr(sp, q)[i, k]
        lim_k = float(np.atleast_1d(limit)[k] if np.ndim(limit) else limit)
        raise ExportError(f"sample {i} (t = {sp.time[i]:.6g} s): {q} of {AXES[k]} = {value:.9g} {unit} "
                          f"violates {name}[{AXES[k]}] = {lim_k:.9g} {unit}", sample=i, limit=f"{name}[{AXES[k]}]")


def _checksum(cols: dict) -> str:
    h = hashlib.sha256()
    for name, arr in cols.items():
        h.update(name.encode())
        h.update(np.ascontiguousarray(arr, dtype="<f8").tobytes())
    return "sha256:" + h.hexdigest()


def export_setpoints(source, path, *, geometry: Geometry | None = None, drive: DriveTrain | None = None) -> str:
    """Check and write setpoints to ``path`` (format by suffix: .csv, .json or .npz).

    ``source`` is a :class:`Setpoints` or a planner ``Trajectory``. Returns the data checksum
    (sha256 over the columns), which is also stored in the file (JSON/NPZ metadata, CSV
    comment line). Raises :class:`ExportError` on any limit violation before writing.
    """
    sp = source if isinstance(source, Setpoints) else Setpoints.from_trajectory(source, geometry=geometry, drive=drive)
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix not in FORMATS:
        raise ExportError(f"unknown export format {suffix!r} for {os.fspath(path)!r}; use one of {FORMATS}")
    check_setpoints(sp)
    cols = sp.columns()
    meta = dict(sp.metadata, package_version=__version__, checksum=_checksum(cols),
                samples=int(sp.time.shape[0]), columns=list(cols))
    if suffix == ".csv":
        units = meta["units"]
        atomic_write_csv(path, [f"{c} [{units[c.rsplit('_', 1)[0]] if c != 'time' else 's'}]" for c in cols],
                         ([repr(float(v)) for v in row] for row in zip(*cols.values())),
                         comments=[json.dumps(meta, sort_keys=True)])
    elif suffix == ".json":
        doc = {"metadata": meta, "data": {c: v.tolist() for c, v in cols.items()}}
        with atomic_write(path) as fh:
            json.dump(doc, fh)
    else:
        with atomic_write(path, "wb") as fh:
            np.savez(fh, metadata=np.array(json.dumps(meta)), **cols)
    return meta["checksum"]


def read_setpoints(path) -> Setpoints:
    """Read an export back (exactly the values written); verifies the stored checksum.

    Raises :class:`ExportError` for a file that is not a complete setpoint export.
    """
    try:
        return _read_setpoints(path)
    except (KeyError, IndexError, TypeError, ValueError) as exc:
        if isinstance(exc, ExportError):
            raise
        raise ExportError(f"{os.fspath(path)!r} is not a complete thrustvec_opt setpoint export "
                          f"({type(exc).__name__}: {exc})") from None


def _read_setpoints(path) -> Setpoints:
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix == ".csv":
        with open(path, newline="", encoding="utf-8") as fh:
            first = fh.readline()
            if not first.startswith("# "):
                raise ExportError(f"{os.fspath(path)!r} is not a thrustvec_opt setpoint CSV (no metadata line)")
            meta = json.loads(first[2:])
            rows = list(csv.reader(fh))
        names = [h.split(" [")[0] for h in rows[0]]
        data = np.array([[float(v) for v in r] for r in rows[1:]])
        cols = {n: data[:, i] for i, n in enumerate(names)}
    elif suffix == ".json":
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
        meta = doc["metadata"]
        cols = {n: np.asarray(v, dtype=float) for n, v in doc["data"].items()}
    elif suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["metadata"]))
            cols = {n: z[n] for n in meta["columns"]}
    else:
        raise ExportError(f"unknown export format {suffix!r}; use one of {FORMATS}")
    if _checksum({n: cols[n] for n in meta["columns"]}) != meta["checksum"]:
        raise ExportError(f"checksum mismatch in {os.fspath(path)!r}: the file was altered or truncated")
    stack = lambda q: np.column_stack([cols[f"{q}_{ax}"] for ax in AXES])  # noqa: E731
    meta = {k: v for k, v in meta.items() if k not in ("checksum", "samples", "columns")}
    return Setpoints(time=cols["time"], strokes=stack("strokes"), velocity=stack("velocity"),
                     acceleration=stack("acceleration"), jerk=stack("jerk"), metadata=meta)
