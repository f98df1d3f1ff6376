"""Calibration studies: the paper's Table 1 read as measurements, and synthetic prototypes of known truth.

:func:`table1_study` fits the geometry to the paper's Table 1 (its typo-corrected form,
:func:`~thrustvec_opt.studies.paper.table1_corrected`: the paper module holds the table as printed
and the correction, this module only reads it). :func:`synthetic_study` builds random prototypes
of the paper geometry, simulates their sensor data (:func:`synthetic_measurements`) and checks
that :func:`~thrustvec_opt.studies.calibration.calibrate` recovers the truth within the
uncertainty it reports. ``thrustvec calibrate`` prints both.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model import attitude
from ..util.resources import progress_bar
from . import paper
from .calibration import CalibrationResult, calibrate
from .extended_model import EXTENDED_PARAMETER_NAMES, ExtendedModel, axis_tilt, nominal_parameters

__all__ = [
    "table1_measurements", "synthetic_measurements", "TABLE1_FREE_SETS", "SYNTHETIC_ERRORS", "table1_study",
    "SyntheticStudy", "synthetic_study", "MAX_SYNTHETIC_SEEDS", "SENSOR_SIGMA_RANGE",
]


def table1_measurements() -> tuple[np.ndarray, np.ndarray]:
    """The paper's Table 1, typo-corrected (:func:`.paper.table1_corrected`), as calibration data.

    The printed row at alpha = 190 deg reads (37.7984, 52.5458) mm; the table's own mirror
    symmetry d2(alpha) = d3(360 deg - alpha) (rows 170 and 190) shows both are typos of
    (34.7984, 52.8458) mm, which is what these data hold.

    Returns
    -------
    strokes : numpy.ndarray, shape (21, 2)
        (d2, d3) [m].
    attitudes : numpy.ndarray, shape (21, 2)
        (alpha, beta) [rad].
    """
    t = paper.table1_corrected()
    return t[:, 3:5] / 1000.0, np.radians(t[:, 1:3])


def synthetic_measurements(p_true, attitudes, sigma_deg: float, seed: int,
                           model: ExtendedModel | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Simulated prototype data.

    Exact encoder strokes of true attitudes under ``p_true`` and the sensor attitude with
    isotropic Gaussian noise of ``sigma_deg`` per tilt component.

    Parameters
    ----------
    p_true : array_like, shape (14,)
        The true extended parameters (SI).
    attitudes : array_like, shape (N, 2)
        True (alpha, beta) [rad].
    sigma_deg : float
        Noise standard deviation per tilt-vector component [deg].
    seed : int
        Seed of :func:`numpy.random.default_rng`.
    model : ExtendedModel, optional
        Reuse a built model.

    Returns
    -------
    strokes : numpy.ndarray, shape (N, 2)
        Encoder readings [m].
    measured : numpy.ndarray, shape (N, 2)
        Noisy sensor (alpha, beta) [rad].

    Raises
    ------
    WorkspaceError
        If a true attitude is unreachable under ``p_true``.
    """
    model = model if model is not None else ExtendedModel()
    ab = np.asarray(attitudes, dtype=float).reshape(-1, 2)
    u = attitude.euler_to_chart(ab[:, 0], ab[:, 1])
    d, h = model.inverse(u, p_true)
    q = axis_tilt(h) + np.random.default_rng(seed).normal(0.0, math.radians(sigma_deg), size=(ab.shape[0], 2))
    a, b = attitude.tilt_to_euler(q)
    return d, np.stack([a, b], axis=-1)


#: The free-parameter sets of :func:`table1_study`: r alone, the lengths, the lengths and offsets.
TABLE1_FREE_SETS = (("r",), ("l1", "l2", "l3", "r", "R"), ("l1", "l2", "l3", "r", "R", "o2", "o3"))
#: Half-widths of the random errors of :func:`synthetic_study`'s prototypes [m, m, rad].
SYNTHETIC_ERRORS = {"lengths": 4e-4, "offsets": 5e-4, "angles": math.radians(0.5)}
#: Most prototypes of one :func:`synthetic_study` (~0.6 CPU s each: a minute). Every one of the
#: seeds 100..199 it then uses by default calibrates at both ends of :data:`SENSOR_SIGMA_RANGE`.
MAX_SYNTHETIC_SEEDS = 100
#: Range of the simulated tilt-sensor noise [rad]: 1e-4 deg (0.36 arcsec, finer than any tilt
#: sensor) to 0.5 deg (a poor MEMS inclinometer). Beyond 0.5 deg the noise swamps the 0.5 deg
#: assembly errors to be found: at 1 deg the reported uncertainties are no longer honest (mean
#: chi-square 47 for 14 dof over the seeds 100..199) and 3 of those 100 fits fail.
SENSOR_SIGMA_RANGE = (math.radians(1e-4), math.radians(0.5))
#: CPU seconds of one prototype's simulation and 14-parameter fit (measured: 0.45-0.7 s).
_SECONDS_PER_PROTOTYPE = 0.6


def table1_study(model: ExtendedModel | None = None) -> list[CalibrationResult]:
    """Calibrate against the paper's Table 1 read as stroke measurements.

    The table's strokes are printed to 1e-4 mm, so they are fitted with the rounding noise
    sigma = 1e-4 mm / sqrt(12) (uniform rounding), for each free set of :data:`TABLE1_FREE_SETS`.

    Parameters
    ----------
    model : ExtendedModel, optional
        The extended model to fit (default: a new one; passing one reuses its compiled functions).

    Returns
    -------
    list of CalibrationResult
        One result per free set, in the order of :data:`TABLE1_FREE_SETS` (kind ``"strokes"``,
        residuals in metres).
    """
    model = model if model is not None else ExtendedModel()
    d, ab = table1_measurements()
    return [calibrate(d, ab, free=free, kind="strokes", sigma=1e-7 / math.sqrt(12), model=model)
            for free in TABLE1_FREE_SETS]


@dataclass(frozen=True)
class SyntheticStudy:
    """Outcome of :func:`synthetic_study`: calibrations of random prototypes of known truth.

    Parameters
    ----------
    results : tuple of CalibrationResult
        One calibration per seed (all 14 parameters free, kind ``"attitude"``).
    true_parameters : ndarray, shape (n_seeds, 14)
        The prototypes' true extended parameters (SI: m, rad).
    chi2 : ndarray, shape (n_seeds,)
        e^T C^-1 e of the parameter error e = fitted - true with the reported covariance C: a
        chi-square variable with 14 degrees of freedom when the covariance is honest.
    sensor_sigma : float
        The simulated tilt-sensor noise [rad].
    attitudes : ndarray, shape (n, 2)
        The commanded attitudes (alpha, beta) [rad].
    """

    results: tuple
    true_parameters: np.ndarray
    chi2: np.ndarray
    sensor_sigma: float
    attitudes: np.ndarray

    @property
    def dof(self) -> int:
        """Degrees of freedom of the summed chi-square (14 per seed)."""
        return int(self.true_parameters.size)


def synthetic_study(seeds: int = 5, *, sensor_sigma: float = math.radians(0.05), first_seed: int = 100,
                    model: ExtendedModel | None = None, progress: bool | None = None) -> SyntheticStudy:
    """Calibrate random prototypes of the paper geometry and compare with their known truth.

    Each prototype perturbs the paper geometry by uniform random errors (lengths +-0.4 mm,
    slider offsets +-0.5 mm, angles +-0.5 deg: :data:`SYNTHETIC_ERRORS`), is "measured" at 37
    attitudes (home and a 12 x 3 grid up to beta = 36.6 deg) with Gaussian tilt-sensor noise,
    and calibrated with all 14 parameters free. The chi-square of the parameter errors against
    the reported covariance tests that the uncertainties are honest.

    Every sample is reachable by its prototype (the errors are far too small to close the bars'
    margins at beta = 36.6 deg), and each fit starts at the measured attitudes.

    Parameters
    ----------
    seeds : int, optional
        Number of prototypes, 1 to :data:`MAX_SYNTHETIC_SEEDS` (default 5).
    sensor_sigma : float, optional
        Tilt-sensor noise standard deviation [rad] (default 0.05 deg), in
        :data:`SENSOR_SIGMA_RANGE` (1e-4 to 0.5 deg).
    first_seed : int, optional
        Seed of the first prototype, >= 0; prototype k uses ``first_seed + k`` (default 100).
    model : ExtendedModel, optional
        The extended model (default: a new one).
    progress : bool or None, optional
        Progress over the prototypes; None (default): when they are expected to take more than
        ~2 s (:func:`~thrustvec_opt.util.resources.progress_bar`).

    Returns
    -------
    SyntheticStudy
        The calibrations, the true parameters and the chi-square of each prototype.

    Raises
    ------
    InputError
        If ``seeds`` is not an integer in [1, :data:`MAX_SYNTHETIC_SEEDS`], ``sensor_sigma`` is
        not a number in :data:`SENSOR_SIGMA_RANGE`, or ``first_seed`` is not an integer >= 0.
    ConvergenceError
        If a fit does not converge (not seen for the seeds 0..399 and the noise range's ends
        on 100..199).
    """
    if isinstance(seeds, bool) or not isinstance(seeds, (int, np.integer)) or not 1 <= seeds <= MAX_SYNTHETIC_SEEDS:
        raise InputError(f"seeds must be an integer in [1, {MAX_SYNTHETIC_SEEDS}] (~{_SECONDS_PER_PROTOTYPE:g} s "
                         f"each), got {seeds!r}")
    lo, hi = SENSOR_SIGMA_RANGE
    if (isinstance(sensor_sigma, bool) or not isinstance(sensor_sigma, (int, float, np.floating))
            or not lo <= sensor_sigma <= hi):
        raise InputError(f"sensor_sigma must be a number in [{lo:.6g}, {hi:.6g}] rad (1e-4 to 0.5 deg), "
                         f"got {sensor_sigma!r}")
    if isinstance(first_seed, bool) or not isinstance(first_seed, (int, np.integer)) or first_seed < 0:
        raise InputError(f"first_seed must be an integer >= 0, got {first_seed!r}")
    model = model if model is not None else ExtendedModel()
    A, B = np.meshgrid(np.radians(np.arange(0, 360, 30.0)), np.radians([10.0, 22.0, 36.6]))
    atts = np.vstack([[0.0, 0.0], np.stack([A.ravel(), B.ravel()], axis=-1)])
    results, truths, chi2 = [], [], []
    e = SYNTHETIC_ERRORS
    for k in progress_bar(range(int(seeds)), desc="synthetic prototypes", unit="prototypes", progress=progress,
                          expected_seconds=seeds * _SECONDS_PER_PROTOTYPE):
        seed = int(first_seed) + k
        rng = np.random.default_rng(seed)
        p_true = nominal_parameters()
        p_true[:5] += rng.uniform(-e["lengths"], e["lengths"], 5)
        p_true[5:7] += rng.uniform(-e["offsets"], e["offsets"], 2)
        p_true[7:14] += rng.uniform(-e["angles"], e["angles"], 7)
        dm, meas = synthetic_measurements(p_true, atts, math.degrees(sensor_sigma), seed, model=model)
        res = calibrate(dm, meas, free=EXTENDED_PARAMETER_NAMES, sigma=sensor_sigma, model=model)
        err = res.parameters - p_true
        results.append(res)
        truths.append(p_true)
        chi2.append(float(err @ np.linalg.solve(res.covariance, err)))
    return SyntheticStudy(results=tuple(results), true_parameters=np.array(truths), chi2=np.array(chi2),
                          sensor_sigma=float(sensor_sigma), attitudes=atts)
