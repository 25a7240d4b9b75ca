"""Reduce long signals to what a figure can show: min/max per pixel column.

A two-hour run recorded at 100 Hz has 720 000 rows; a figure is about 1000 pixels wide.
Drawing every row costs minutes and shows nothing more than the minimum and maximum of the
rows that fall on each pixel column, which is what an oscilloscope's peak-detect mode and
datashader draw. :func:`minmax_bins` computes them (``numpy.minimum.reduceat``); every
time-series figure of the report goes through :func:`plot_envelope`.
"""

from __future__ import annotations

import numpy as np

from ..analysis.spectrum import median

__all__ = ["PIXELS", "bin_starts", "minmax_bins", "plot_envelope", "merge_intervals"]

#: Bins of an envelope: about the plotting width of the report's 10-inch figures at 110 dpi.
PIXELS = 1000


def bin_starts(n: int, bins: int, breaks: np.ndarray | None = None) -> np.ndarray:
    """Start indices of ``bins`` nearly equal bins of ``n`` samples, also starting a bin at
    each index of ``breaks`` (the first sample after a gap), so no bin spans a gap."""
    starts = np.linspace(0, n, max(1, bins) + 1)[:-1].astype(np.int64)
    if breaks is not None and len(breaks):
        starts = np.union1d(starts, np.asarray(breaks, dtype=np.int64))
    return np.unique(starts[(starts >= 0) & (starts < n)])


def minmax_bins(x: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum and maximum of ``x`` over each bin ``x[starts[i]:starts[i+1]]`` (the last bin
    runs to the end). NaN samples are ignored; a bin of NaN only gives NaN.

    Parameters
    ----------
    x : ndarray, shape (n,)
    starts : ndarray of int
        Increasing start indices, the first 0.

    Returns
    -------
    lo, hi : ndarray, shape (len(starts),)
    """
    x = np.asarray(x, dtype=float)
    return np.fmin.reduceat(x, starts), np.fmax.reduceat(x, starts)


def _gap_breaks(t: np.ndarray) -> np.ndarray:
    """Indices of the first sample after each gap in time (between recording windows)."""
    if t.size < 3:
        return np.empty(0, dtype=np.int64)
    dt = np.diff(t)
    return np.nonzero(dt > 1.5 * median(dt))[0] + 1


def plot_envelope(
    t: np.ndarray, x: np.ndarray, bins: int = PIXELS
) -> tuple[np.ndarray, np.ndarray]:
    """A line to draw for a long signal: at most ``bins`` bins, each drawn as its minimum and
    maximum at the bin's middle time, so every peak of the raw data survives; NaN separates
    the recording windows so no line is drawn across a gap.

    Signals no longer than ``2·bins`` come back as they are (with the NaN at gaps).

    Returns
    -------
    t, x : ndarray
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    breaks = _gap_breaks(t)
    if t.size <= 2 * bins:
        if breaks.size:
            t = np.insert(t, breaks, np.nan)
            x = np.insert(x, breaks, np.nan)
        return t, x
    starts = bin_starts(t.size, bins, breaks)
    lo, hi = minmax_bins(x, starts)
    ends = np.append(starts[1:], t.size) - 1
    mid = 0.5 * (t[starts] + t[ends])
    t_out = np.repeat(mid, 2)
    x_out = np.column_stack([lo, hi]).ravel()
    if breaks.size:  # NaN after the last bin of each recording window
        cut = 2 * np.searchsorted(starts, breaks)
        t_out = np.insert(t_out, cut, np.nan)
        x_out = np.insert(x_out, cut, np.nan)
    return t_out, x_out


def merge_intervals(
    start: np.ndarray, end: np.ndarray, min_gap: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Join intervals that overlap or lie closer than ``min_gap`` (one pixel of the axis,
    say), so thousands of bounce events shade as a few bands.

    Returns
    -------
    start, end : ndarray
        Sorted, disjoint intervals covering all of the given ones.
    """
    a = np.asarray(start, dtype=float)
    b = np.asarray(end, dtype=float)
    if a.size == 0:
        return a, b
    order = np.argsort(a)
    a, b = a[order], np.maximum.accumulate(b[order])
    new = np.concatenate([[True], a[1:] > b[:-1] + min_gap])
    first = np.nonzero(new)[0]
    last = np.append(first[1:], a.size) - 1
    return a[first], b[last]
