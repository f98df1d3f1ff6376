"""The one figure style of the package: resolution, fonts, legend placement, angle axes, labels.

Every figure of :mod:`thrustvec_opt.plotting` is built with :func:`new_figure` and saved with
:func:`save`, so a change of style is made here once. Axes speak mm and degrees (the API is SI).
"""
from __future__ import annotations

import functools
import re

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure

from ..util.fileio import atomic_savefig

__all__ = ["DPI", "FONT_SIZE", "new_figure", "styled", "save", "legend_below", "legend_right",
           "alpha_deg_unwrapped", "min_yrange", "constraint_label", "LIMIT_STYLE"]

#: Resolution of every saved figure [dots per inch].
DPI = 150
#: Base font size [pt]; legends and annotations use ``FONT_SIZE - 1``.
FONT_SIZE = 9
#: Line style of a limit (a horizontal line marking a bound): always given a legend entry.
LIMIT_STYLE = {"color": "0.25", "ls": "--", "lw": 0.9}
_RC = {"font.size": FONT_SIZE, "axes.titlesize": FONT_SIZE + 1, "axes.labelsize": FONT_SIZE,
       "legend.fontsize": FONT_SIZE - 1, "xtick.labelsize": FONT_SIZE - 1, "ytick.labelsize": FONT_SIZE - 1,
       "axes.grid": True, "grid.alpha": 0.3, "savefig.dpi": DPI, "figure.dpi": DPI}


def new_figure(figsize: tuple[float, float], **kwargs) -> Figure:
    """A :class:`~matplotlib.figure.Figure` in the package style (constrained layout).

    Parameters
    ----------
    figsize : (float, float)
        Width and height [inch].
    **kwargs
        Passed to :class:`~matplotlib.figure.Figure`.

    Returns
    -------
    Figure
        Not attached to pyplot (no global state; draw it with any backend or save it).
    """
    kwargs.setdefault("layout", "constrained")
    return Figure(figsize=figsize, dpi=DPI, **kwargs)


def styled(fn):
    """Decorate a figure function: its axes and artists are created under the package's rc
    settings (fonts, grid), without changing the caller's global matplotlib state.

    Parameters
    ----------
    fn : callable
        A function that builds and returns a figure (or draws one to a file).

    Returns
    -------
    callable
        ``fn`` run inside ``matplotlib.rc_context`` of the package style.
    """
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with mpl.rc_context(_RC):
            return fn(*args, **kwargs)
    return wrapper


def save(fig: Figure, path, **kwargs):
    """Save ``fig`` atomically at :data:`DPI` (:func:`~thrustvec_opt.util.fileio.atomic_savefig`).

    Parameters
    ----------
    fig : Figure
        The figure to save (e.g. from :func:`new_figure`).
    path : str or Path
        Target file; the format follows its suffix (``.png``, ``.svg``, ``.pdf``).
    **kwargs
        Passed to ``savefig`` (``dpi`` is :data:`DPI` and ``bbox_inches`` ``"tight"`` unless
        given).

    Returns
    -------
    Path
        The written path.

    Raises
    ------
    OutputPathError
        If ``path`` is an existing folder or a read-only file (nothing is written).
    """
    kwargs.setdefault("dpi", DPI)
    return atomic_savefig(fig, path, **kwargs)


def legend_below(ax, handles=None, labels=None, *, ncol: int | None = None, **kwargs):
    """Place a legend under ``ax``, outside the data (below the x label).

    Parameters
    ----------
    ax : Axes
        The axes the legend belongs to (placed below it, centred).
    handles, labels : list, optional
        As for :meth:`~matplotlib.axes.Axes.legend`; default: the labelled artists of ``ax``.
    ncol : int, optional
        Columns (default: up to 4, as many as entries).
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.legend` (defaults: ``fontsize`` FONT_SIZE - 1,
        ``bbox_to_anchor`` (0.5, -0.22) in axes coordinates, ``frameon`` False).

    Returns
    -------
    Legend
        The legend, anchored by its upper centre.
    """
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    ncol = ncol or max(1, min(4, len(handles)))
    kwargs.setdefault("fontsize", FONT_SIZE - 1)
    kwargs.setdefault("bbox_to_anchor", (0.5, -0.22))
    kwargs.setdefault("frameon", False)
    return ax.legend(handles, labels, loc="upper center", ncol=ncol, **kwargs)


def legend_right(ax, handles=None, labels=None, **kwargs):
    """Place a legend to the right of ``ax``, outside the data.

    Parameters
    ----------
    ax : Axes
        The axes the legend belongs to (placed to its right, top-aligned).
    handles, labels : list, optional
        As for :meth:`~matplotlib.axes.Axes.legend`; default: the labelled artists of ``ax``.
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.legend` (defaults: ``fontsize`` FONT_SIZE - 1,
        ``borderaxespad`` 0, ``bbox_to_anchor`` (1.03, 1.0) in axes coordinates, ``frameon``
        False).

    Returns
    -------
    Legend
        The legend, anchored by its upper left corner.
    """
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    kwargs.setdefault("fontsize", FONT_SIZE - 1)
    kwargs.setdefault("borderaxespad", 0.0)
    kwargs.setdefault("bbox_to_anchor", (1.03, 1.0))
    kwargs.setdefault("frameon", False)
    return ax.legend(handles, labels, loc="upper left", **kwargs)


def alpha_deg_unwrapped(alpha, valid=None) -> np.ndarray:
    """Precession [rad] as continuous degrees for a time plot: never a vertical 360 -> 0 line.

    Each run of consecutive ``valid`` samples is unwrapped (``numpy.unwrap``) and starts in
    [0, 360); invalid samples are NaN, so the plot breaks there (alpha is undefined at beta = 0,
    where a slew through home flips it by 180 deg).

    Parameters
    ----------
    alpha : array-like, shape (N,)
        Angles [rad].
    valid : array-like of bool, shape (N,), optional
        Where alpha is meaningful (default: everywhere).

    Returns
    -------
    ndarray, shape (N,)
        Degrees; NaN where not valid.
    """
    alpha = np.asarray(alpha, dtype=float)
    valid = np.ones(alpha.shape, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    out = np.full(alpha.shape, np.nan)
    edges = np.flatnonzero(np.diff(np.r_[False, valid, False].astype(int)))
    for lo, hi in zip(edges[::2], edges[1::2]):
        run = np.degrees(np.unwrap(alpha[lo:hi]))
        out[lo:hi] = run - 360.0 * np.floor(run[0] / 360.0)
    return out


def min_yrange(ax, span: float) -> None:
    """Widen the y-range of ``ax`` to at least ``span`` (data units) about its centre.

    A constant signal (beta on a coning path) would otherwise be autoscaled to its rounding
    noise (a 1e-9 deg range with an offset label).

    Parameters
    ----------
    ax : Axes
        The axes whose y limits are widened (and the offset notation of its y ticks turned off).
    span : float
        Smallest visible range, in the axis' data units (> 0).
    """
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)
    ax.ticklabel_format(axis="y", useOffset=False)


_LABELS = (
    (r"assembly_bar(\d)", r"closure of bar \1"),
    (r"stroke_min_d(\d)", r"stroke min, slider \1"),
    (r"stroke_max_d(\d)", r"stroke max, slider \1"),
    (r"cone_S(\d)", r"cone limit at S\1"),
    (r"clearance_bar(\d)_bar(\d)", r"clearance bar \1 / bar \2"),
    (r"clearance_bar(\d)_(\w+)", r"clearance bar \1 / \2"),
    (r"singularity", "singularity margin"),
    (r"paper_s5_spindle", "paper Sec. 5 criterion (spindle)"),
    (r"paper_s5", "paper Sec. 5 criterion"),
    (r"beta_limit", "none up to 89 deg"),
)


def constraint_label(name: str) -> str:
    """A human label of a constraint name (``"cone_S3"`` -> ``"cone limit at S3"``).

    Parameters
    ----------
    name : str
        A name of :func:`thrustvec_opt.analysis.constraints.constraint_names` (or ``"a+b"`` at a corner,
        or ``"beta_limit"``).

    Returns
    -------
    str
        The label; an unknown name is returned unchanged.
    """
    if "+" in name:
        return " + ".join(constraint_label(n) for n in name.split("+"))
    for pattern, label in _LABELS:
        if re.fullmatch(pattern, name):
            return re.sub(pattern, label, name)
    return name
