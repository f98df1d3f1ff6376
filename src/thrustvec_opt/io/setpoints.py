"""Export of planned setpoints to the actuators: CSV, JSON and NumPy ``.npz`` (SI units).

Export refuses any trajectory whose samples violate a limit (stroke range, velocity,
acceleration, jerk), naming the first offending sample and limit; every file is written
atomically; :func:`read_setpoints` reads each format back bit for bit.

A :class:`~thrustvec_opt.model.drive.DriveTrain` turns the strokes into the motor columns.
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import zipfile
import zlib
from dataclasses import dataclass

import numpy as np

from ..errors import ExportError
from ..model.drive import MAX_COUNTS, AxisDrive, DriveTrain
from ..model.geometry import AXES, Geometry
from ..util.fileio import atomic_write, atomic_write_csv, check_writable
from ..util.version import __version__

# AxisDrive and DriveTrain live in model.drive; listed here because the files carry them
__all__ = ["AxisDrive", "DriveTrain", "Setpoints", "ExportError", "check_setpoints", "export_setpoints",
           "read_setpoints", "file_sha256", "FORMATS", "FORMAT_VERSION", "UNITS"]

#: Supported export formats (by file suffix).
FORMATS = (".csv", ".json", ".npz")
#: The file format written and the only one read: version 2's checksum covers the metadata too
#: (version 1's covered the data columns alone, so its metadata could be edited unnoticed).
FORMAT_NAME = "thrustvec_opt setpoints"
FORMAT_VERSION = 2
#: The SI unit of every column quantity (the format's, fixed: the data are SI).
UNITS = {"time": "s", "strokes": "m", "velocity": "m/s", "acceleration": "m/s^2", "jerk": "m/s^3",
         "motor_position": "counts", "motor_velocity": "counts/s", "motor_acceleration": "counts/s^2"}
#: Relative slack on limit checks: ruckig's own profiles meet limits to ~1e-12 relative.
LIMIT_RTOL = 1e-9


@dataclass(frozen=True)
class Setpoints:
    """Sampled actuator setpoints (what an export holds).

    Parameters
    ----------
    time : numpy.ndarray, shape (N,)
        Sample times [s], uniform at ``metadata["rate_hz"]``.
    strokes : numpy.ndarray, shape (N, 2)
        (d2, d3) [m].
    velocity : numpy.ndarray, shape (N, 2)
        [m/s].
    acceleration : numpy.ndarray, shape (N, 2)
        [m/s^2].
    jerk : numpy.ndarray, shape (N, 2)
        [m/s^3].
    metadata : dict
        ``rate_hz``, ``geometry``, ``limits``, ``units``, ``drive`` and the format's keys (see
        :meth:`from_trajectory`).
    """

    time: np.ndarray
    strokes: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    metadata: dict

    @classmethod
    def from_trajectory(cls, trajectory, *, geometry: Geometry | None = None,
                        drive: DriveTrain | None = None) -> Setpoints:
        """Setpoints of a planner :class:`~thrustvec_opt.planning.Trajectory` with its metadata.

        Parameters
        ----------
        trajectory : Trajectory
            A planned trajectory (its rate, limits and samples are used).
        geometry : Geometry, optional
            Default: the trajectory's own ``geometry``.
        drive : DriveTrain, optional
            Adds motor-unit columns to the export.

        Returns
        -------
        Setpoints
            Arrays copied as float, metadata with the format name, SI units, rate [Hz], geometry,
            limits and drive.

        Raises
        ------
        ExportError
            If neither ``geometry`` nor the trajectory gives a geometry.
        """
        geometry = geometry or getattr(trajectory, "geometry", None)
        if geometry is None:
            raise ExportError("the trajectory carries no geometry: pass geometry=...")
        limits = trajectory.limits
        meta = {
            "format": f"{FORMAT_NAME} {FORMAT_VERSION}",
            "units": dict(UNITS),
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
        """Named columns in export order, motor units included when a drive is set.

        Returns
        -------
        dict of str to numpy.ndarray
            ``time``, then ``strokes_d2``, ``strokes_d3``, ``velocity_d2`` ... ``jerk_d3`` (SI), then
            with a drive ``motor_position_d2``, ``motor_velocity_d2``, ``motor_acceleration_d2``, ...
            [counts, counts/s, counts/s^2]; each shape (N,).
        """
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
    """Check setpoints for export: every limit, and that the columns describe one motion.

    Also checks shapes, finiteness, the metadata and a uniform time grid at the stated rate.

    Parameters
    ----------
    sp : Setpoints
        The setpoints.

    Raises
    ------
    ExportError
        At the first sample violating a limit (stroke range, v_max, a_max, j_max, with a
        relative slack of :data:`LIMIT_RTOL`), by the columns or by the strokes' own finite
        differences, or for columns that do not integrate to each other; and for wrong shapes,
        non-finite values, incomplete metadata, non-SI units or a non-uniform time grid.
    """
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
    _check_metadata(sp)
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
    _check_strokes_themselves(sp, rate, lim)


def _check_metadata(sp: Setpoints) -> None:
    """The metadata an export needs, with the format's units: else an ExportError naming the key."""
    meta = sp.metadata
    if not isinstance(meta, dict):
        raise ExportError(f"Setpoints.metadata must be a dict, got {type(meta).__name__}")
    for key in ("rate_hz", "geometry", "limits", "units"):
        if key not in meta:
            raise ExportError(f"Setpoints.metadata lacks {key!r} (needed by every export format)")
    rate = meta["rate_hz"]
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not (math.isfinite(rate) and rate > 0):
        raise ExportError(f"metadata['rate_hz'] must be a finite rate > 0 Hz, got {rate!r}")
    for name in ("v_max", "a_max", "j_max"):
        value = np.asarray(meta["limits"].get(name, np.nan) if isinstance(meta["limits"], dict) else np.nan,
                           dtype=float)
        if value.shape not in ((), (2,)) or not np.all(np.isfinite(value) & (value > 0)):
            raise ExportError(f"metadata['limits'][{name!r}] must be one or two finite limits > 0, "
                              f"got {meta['limits'].get(name) if isinstance(meta['limits'], dict) else None!r}")
    units = meta["units"] if isinstance(meta["units"], dict) else {}
    needed = ["time", "strokes", "velocity", "acceleration", "jerk"]
    if meta.get("drive"):
        needed += ["motor_position", "motor_velocity", "motor_acceleration"]
    missing = [q for q in needed if q not in units]
    if missing:
        raise ExportError(f"metadata['units'] lacks the unit of {', '.join(map(repr, missing))} "
                          f"(the format's: {', '.join(f'{q} [{UNITS[q]}]' for q in missing)})")
    wrong = [q for q in needed if units[q] != UNITS[q]]
    if wrong:
        q = wrong[0]
        raise ExportError(f"metadata['units'][{q!r}] = {units[q]!r}, but setpoint files hold {q} in {UNITS[q]!r} "
                          f"(SI): convert the data")


def _check_strokes_themselves(sp: Setpoints, rate: float, lim: dict) -> None:
    """The strokes' own finite differences at the file's rate against the limits, and the v/a/j
    columns against the strokes: the stated columns alone could hide a jump in the strokes.

    For samples of a profile whose k-th derivative is bounded by L, the k-th divided
    difference equals that derivative somewhere in between (mean value theorem), so it is
    bounded by L too (up to rounding, allowed for). Each column must integrate to the one
    below it by the trapezoidal rule within the rule's error bound under the jerk limit J
    (Peano kernels): h^3 J / 12 for the strokes (taken twice, as slack), h^2 J / 4 for the
    velocity. For the acceleration, a piecewise-constant (ruckig) or smooth jerk with at most
    one switch per tick gives h |j_(i+1) - j_i| / 2; a tick holding a whole segment shorter
    than itself can exceed that (up to 2 h J), so up to max(8, 1 %) such ticks are accepted.
    """
    h = 1.0 / rate
    d = sp.strokes
    eps = np.finfo(float).eps
    limits = {q: np.broadcast_to(np.asarray(lim[q], dtype=float), (2,)) for q in ("v_max", "a_max", "j_max")}
    scale = np.max(np.abs(d), axis=0) + 1e-3  # [m] per axis, for the rounding allowance
    diff = d
    for k, (name, q, unit) in enumerate((("v_max", "velocity", "m/s"), ("a_max", "acceleration", "m/s^2"),
                                         ("j_max", "jerk", "m/s^3")), start=1):
        diff = np.diff(diff, axis=0)
        if diff.shape[0] == 0:
            break
        fd = diff / h**k
        allowed = limits[name] * (1 + LIMIT_RTOL) + 4 * 2**k * eps * scale / h**k
        hit = np.argwhere(np.abs(fd) > allowed)
        if hit.size:
            i, ax = (int(x) for x in hit[0])
            raise ExportError(f"samples {i}-{i + k} (t = {sp.time[i]:.6g} s): the strokes of {AXES[ax]} imply a {q} "
                              f"of {fd[i, ax]:.6g} {unit} (finite difference at {rate:g} Hz), beyond "
                              f"{name}[{AXES[ax]}] = {limits[name][ax]:.9g} {unit}", sample=i,
                              limit=f"{name}[{AXES[ax]}]")
    J = limits["j_max"]
    jerk_step = 0.5 * h * np.abs(np.diff(sp.jerk, axis=0))
    pairs = (("strokes", "velocity", 2 * h**3 * J / 12, "m", 0),
             ("velocity", "acceleration", h**2 * J / 4, "m/s", 0),
             ("acceleration", "jerk", jerk_step, "m/s^2", max(8, sp.time.size // 100)))
    for lower, upper, bound, unit, tolerated in pairs:
        x, dx = getattr(sp, lower), getattr(sp, upper)
        err = np.diff(x, axis=0) - 0.5 * h * (dx[1:] + dx[:-1])
        allowed = bound + 8 * eps * (np.max(np.abs(x), axis=0) + h * np.max(np.abs(dx), axis=0)) + 1e-300
        over = np.abs(err) > allowed
        hard = np.abs(err) > 2 * h * J + allowed if tolerated else over
        if np.count_nonzero(np.any(over, axis=1)) > tolerated or np.any(hard):
            i, ax = (int(v) for v in np.argwhere(hard if np.any(hard) else over)[0])
            raise ExportError(f"samples {i}-{i + 1} (t = {sp.time[i]:.6g} s): the {upper} column of {AXES[ax]} does "
                              f"not integrate to its {lower} (trapezoid mismatch {err[i, ax]:.3g} {unit}, at most "
                              f"{allowed[i, ax] if np.ndim(allowed) == 2 else allowed[ax]:.3g} {unit} under j_max; "
                              f"{np.count_nonzero(np.any(over, axis=1))} such ticks): the columns do not describe "
                              f"one motion", sample=i, limit=f"{upper}[{AXES[ax]}]")


def _check_columns(cols: dict, where: str) -> None:
    """Every column finite, every motor position within the counts a float64 holds exactly."""
    for name, arr in cols.items():
        values = np.asarray(arr, dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            i = int(bad[0])
            raise ExportError(f"{where}: sample {i}: column {name} is {float(values[i])!r}, not a finite number",
                              sample=i, limit=name)
        if name.startswith("motor_position"):
            over = np.flatnonzero(np.abs(values) > MAX_COUNTS)
            if over.size:
                i = int(over[0])
                raise ExportError(f"{where}: sample {i}: column {name} = {values[i]:.6g} counts is beyond 2**53 "
                                  f"counts (the drive's counts per metre are out of any physical range)",
                                  sample=i, limit=name)


def _csv_header(meta: dict) -> list[str]:
    """The CSV header row: each column with its unit, ``name [unit]`` (from the metadata, so the
    labels are covered by the checksum through it)."""
    units = meta["units"]
    return [f"{c} [{units[c.rsplit('_', 1)[0]] if c != 'time' else 's'}]" for c in meta["columns"]]


def _checksum(meta: dict, cols: dict) -> str:
    """sha256 over the metadata (canonical JSON, without the checksum itself) and the columns."""
    h = hashlib.sha256()
    h.update(json.dumps({k: v for k, v in meta.items() if k != "checksum"}, sort_keys=True,
                        separators=(",", ":")).encode())
    for name, arr in cols.items():
        h.update(name.encode())
        h.update(np.ascontiguousarray(arr, dtype="<f8").tobytes())
    return "sha256:" + h.hexdigest()


def file_sha256(path) -> str:
    """sha256 of a file's bytes, as ``sha256sum`` prints it (hex digest).

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    str
        64 hex digits.
    """
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _check_forces(trajectory) -> None:
    """A trajectory planned under a force limit carries its actuator forces: refuse one whose
    forces exceed f_max (to 1 + 1e-6), naming the first offending sample."""
    forces = getattr(trajectory, "forces", None)
    f_max = getattr(getattr(trajectory, "limits", None), "f_max", None)
    if forces is None or f_max is None:
        return
    ratio = np.abs(np.asarray(forces, dtype=float)) / np.asarray(f_max, dtype=float)[None, :]
    bad = np.argwhere(ratio > 1.0 + 1e-6)
    if bad.size:
        i, k = (int(v) for v in bad[0])
        raise ExportError(f"sample {i} (t={float(trajectory.time[i]):.6g} s) needs |f{k + 2}| = "
                          f"{abs(forces[i][k]):.6g} N "
                          f"> f_max[d{k + 2}] = {f_max[k]:.6g} N", sample=i, limit=f"f_max[d{k + 2}]")


def export_setpoints(source, path, *, geometry: Geometry | None = None, drive: DriveTrain | None = None) -> str:
    """Check and write setpoints to ``path`` (format by suffix: .csv, .json or .npz).

    Nothing is written unless every check passes, and the file is written atomically.

    Parameters
    ----------
    source : Setpoints or Trajectory
        What to export.
    path : str or pathlib.Path
        Target file; the suffix chooses the format.
    geometry : Geometry, optional
        For a Trajectory without its own geometry.
    drive : DriveTrain, optional
        For a Trajectory: adds motor-unit columns.

    Returns
    -------
    str
        The content checksum ``"sha256:<hex>"`` (over the metadata and the columns; the same for
        CSV, JSON and NPZ of one export, and not the hash of the file's bytes, see
        :func:`file_sha256`), which is also stored in the file (JSON/NPZ metadata, CSV comment
        line).

    Raises
    ------
    ExportError
        Before writing: for an unknown suffix, on any limit violation, by the columns or by the
        strokes' own finite differences, and on columns that do not describe one motion (see
        :func:`check_setpoints`).
    OutputPathError
        If ``path`` cannot be written (checked before the work).
    """
    if not isinstance(source, Setpoints):
        _check_forces(source)
    sp = source if isinstance(source, Setpoints) else Setpoints.from_trajectory(source, geometry=geometry, drive=drive)
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix not in FORMATS:
        raise ExportError(f"unknown export format {suffix!r} for {os.fspath(path)!r}; use one of {FORMATS}")
    check_writable(path)
    check_setpoints(sp)
    cols = sp.columns()
    _check_columns(cols, "export")
    meta = dict(sp.metadata, format=f"{FORMAT_NAME} {FORMAT_VERSION}", package_version=__version__,
                samples=int(sp.time.shape[0]), columns=list(cols))
    meta = json.loads(json.dumps(meta))  # as it will read back (numpy scalars, tuples -> JSON)
    meta["checksum"] = _checksum(meta, cols)
    if suffix == ".csv":
        atomic_write_csv(path, _csv_header(meta),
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

    Parameters
    ----------
    path : str or pathlib.Path
        A .csv, .json or .npz file written by :func:`export_setpoints`.

    Returns
    -------
    Setpoints
        The data (SI) and the metadata (without checksum, samples and columns).

    Raises
    ------
    ExportError
        For a file that is not a complete setpoint export of this format version, or whose
        checksum does not match (altered or truncated). A missing file raises
        FileNotFoundError.
    """
    try:
        return _read_setpoints(path)
    # what a damaged file can raise from the parsers (zipfile: NotImplementedError for an unknown
    # compression method, RuntimeError for an "encrypted" entry; numpy: a header's shape too
    # large to allocate or to index)
    except (KeyError, IndexError, TypeError, ValueError, EOFError, OverflowError, MemoryError, NotImplementedError,
            RuntimeError, zipfile.BadZipFile, zlib.error) as exc:
        if isinstance(exc, ExportError):
            raise
        raise ExportError(f"{os.fspath(path)!r} is not a complete thrustvec_opt setpoint export "
                          f"({type(exc).__name__}: {exc})") from None


def _check_format_version(meta, path) -> None:
    fmt = meta.get("format") if isinstance(meta, dict) else None
    name, _, version = str(fmt).rpartition(" ")
    if name != FORMAT_NAME:
        raise ExportError(f"{os.fspath(path)!r} is not a thrustvec_opt setpoint export (format {fmt!r})")
    if version != str(FORMAT_VERSION):
        why = (" (its checksum does not cover the metadata: export it again)" if version == "1"
               else " (written by a newer thrustvec_opt?)")
        raise ExportError(f"{os.fspath(path)!r} has setpoint format version {version!r}; thrustvec_opt "
                          f"{__version__} reads version {FORMAT_VERSION} only{why}")


def _read_setpoints(path) -> Setpoints:
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix == ".csv":
        with open(path, newline="", encoding="utf-8") as fh:
            first = fh.readline()
            if not first.startswith("# "):
                raise ExportError(f"{os.fspath(path)!r} is not a thrustvec_opt setpoint CSV (no metadata line)")
            meta = json.loads(first[2:])
            rows = list(csv.reader(fh))
        header = rows[0]
        names = list(meta["columns"])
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
    _check_format_version(meta, path)
    if _checksum(meta, {n: cols[n] for n in meta["columns"]}) != meta["checksum"]:
        raise ExportError(f"checksum mismatch in {os.fspath(path)!r}: the file (data or metadata) was altered "
                          f"or truncated")
    if suffix == ".csv" and header != _csv_header(meta):
        # the labels are not data: the checksum covers them through the metadata they must repeat
        raise ExportError(f"{os.fspath(path)!r}: the CSV header {header!r:.200} does not match its metadata "
                          f"(columns and units, covered by the checksum): the file was altered")
    _check_columns({n: cols[n] for n in meta["columns"]}, repr(os.fspath(path)))
    stack = lambda q: np.column_stack([cols[f"{q}_{ax}"] for ax in AXES])  # noqa: E731
    meta = {k: v for k, v in meta.items() if k not in ("checksum", "samples", "columns")}
    return Setpoints(time=cols["time"], strokes=stack("strokes"), velocity=stack("velocity"),
                     acceleration=stack("acceleration"), jerk=stack("jerk"), metadata=meta)
