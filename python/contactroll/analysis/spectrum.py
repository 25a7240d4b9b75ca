"""Spectra of recorded signals: amplitude spectrum, Welch PSD, dominant peaks.

Small pure functions over scipy.signal, in the style of scipy.signal itself. Times in s,
frequencies in Hz; amplitudes in the unit of the signal.

The summary of every run takes a Hann spectrum and its peaks: that path is plain NumPy (the
same numbers as ``scipy.signal.periodogram`` and ``find_peaks(distance=...)``), because
importing scipy.signal costs about 0.6 s, more than simulating the default scenario. Other
windows and the Welch PSD import it when called.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "median",
    "sample_rate",
    "amplitude_spectrum",
    "welch_psd",
    "dominant_peaks",
    "window_slice",
    "aliased_excitations",
]


def median(x: np.ndarray) -> float:
    """``np.median`` of a 1-D array of finite numbers (the same value: the middle one, or the
    mean of the two middle ones), without the NaN check that makes ``np.median`` import
    ``numpy.ma`` (10 ms of every run's summary and report)."""
    x = np.asarray(x, dtype=float).ravel()
    if x.size == 0:
        return math.nan
    lo, hi = (x.size - 1) // 2, x.size // 2
    part = np.partition(x, [lo, hi])
    return float((part[lo] + part[hi]) / 2.0)


def sample_rate(t: np.ndarray, rtol: float = 1e-3) -> float:
    """Sample rate of uniformly sampled times.

    Parameters
    ----------
    t : array_like
        Sample times, s, increasing.
    rtol : float, optional
        Allowed relative deviation of any step from the median step.

    Returns
    -------
    float
        ``1 / dt``, Hz.

    Raises
    ------
    ValueError
        If fewer than two samples are given or the sampling is not uniform (a gap between
        recording windows, say).
    """
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        raise ValueError("need at least two samples for a spectrum")
    dt = np.diff(t)
    step = median(dt)
    if step <= 0 or np.max(np.abs(dt - step)) > rtol * step + 1e-12:
        raise ValueError("samples are not uniformly spaced in time")
    return 1.0 / step


def window_slice(t: np.ndarray, t0: float, t1: float) -> slice:
    """Index slice of the samples with ``t0 <= t <= t1`` (``t`` sorted)."""
    t = np.asarray(t)
    lo = int(np.searchsorted(t, t0, side="left"))
    hi = int(np.searchsorted(t, t1, side="right"))
    return slice(lo, hi)


def amplitude_spectrum(
    t: np.ndarray,
    x: np.ndarray,
    window: str | tuple = "hann",
    detrend: str | bool = "linear",
    nfft: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum, scaled so a sine of amplitude A shows a peak of A.

    Parameters
    ----------
    t : array_like
        Uniform sample times, s.
    x : array_like
        Signal samples.
    window : str or tuple, optional
        Window passed to :func:`scipy.signal.get_window`. ``"hann"`` separates close peaks;
        ``"flattop"`` reads amplitudes between bins to a fraction of a percent.
    detrend : {"linear", "constant", False}, optional
        Trend removed before the transform; ``"linear"`` also removes the slow retreat of the
        contact roll as the wound roll grows.
    nfft : int, optional
        Length of the transform (zero padding interpolates the spectrum).

    Returns
    -------
    freqs : ndarray
        Frequencies, Hz.
    amplitudes : ndarray
        Peak amplitudes, unit of ``x``.

    Notes
    -----
    ``scipy.signal.periodogram`` with ``scaling="spectrum"`` divides by the coherent gain of
    the window squared and doubles the one-sided bins, so a sine gives ``A**2 / 2`` at its bin;
    the amplitude is the square root of twice that (DC and Nyquist are not doubled).
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.shape != x.shape:
        raise ValueError("t and x must have the same shape")
    fs = sample_rate(t)
    n = x.size if nfft is None else nfft
    if window == "hann" and n >= x.size and detrend in ("linear", "constant", False):
        return _hann_amplitude_spectrum(x, fs, n, detrend)
    from scipy import signal

    freqs, power = signal.periodogram(
        x, fs=fs, window=window, nfft=nfft, detrend=detrend, scaling="spectrum"
    )
    amps = np.sqrt(power)
    last = amps.size if n % 2 else amps.size - 1  # Nyquist bin exists only for even n
    amps[1:last] *= math.sqrt(2.0)
    return freqs, amps


def _hann_amplitude_spectrum(
    x: np.ndarray, fs: float, nfft: int, detrend: str | bool
) -> tuple[np.ndarray, np.ndarray]:
    """``periodogram(x, fs, "hann", nfft, detrend, scaling="spectrum")`` as amplitudes, in
    NumPy: periodic Hann window, amplitude ``2·|X|/Σw`` (``|X|/Σw`` at DC and Nyquist)."""
    if detrend == "linear":
        k = np.arange(x.size) - 0.5 * (x.size - 1)
        # Sums, not np.dot: a BLAS dot of this length starts OpenBLAS's threads, which spin
        # for 10-20 ms of CPU (the summary of every run takes this spectrum).
        x = x - x.mean() - k * (np.sum(x * k) / max(np.sum(k * k), 1e-300))
    elif detrend == "constant":
        x = x - x.mean()
    w = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(x.size) / x.size)
    amps = np.abs(np.fft.rfft(x * w, n=nfft)) * (2.0 / w.sum())
    amps[0] *= 0.5
    if nfft % 2 == 0:
        amps[-1] *= 0.5  # the Nyquist bin is not doubled
    return np.fft.rfftfreq(nfft, 1.0 / fs), amps


def welch_psd(
    t: np.ndarray,
    x: np.ndarray,
    nperseg: int | None = None,
    window: str = "hann",
    detrend: str | bool = "constant",
) -> tuple[np.ndarray, np.ndarray]:
    """Power spectral density by Welch's method.

    Parameters
    ----------
    t : array_like
        Uniform sample times, s.
    x : array_like
        Signal samples.
    nperseg : int, optional
        Segment length; default a quarter of the signal (at least 16 samples).
    window : str, optional
        Window of each segment.
    detrend : {"constant", "linear", False}, optional
        Trend removed from each segment.

    Returns
    -------
    freqs : ndarray
        Frequencies, Hz.
    psd : ndarray
        One-sided PSD, unit of ``x`` squared per Hz; integrates to the variance of ``x``.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    fs = sample_rate(t)
    if nperseg is None:
        nperseg = max(16, x.size // 4)
    from scipy import signal

    return signal.welch(
        x, fs=fs, window=window, nperseg=min(nperseg, x.size), detrend=detrend, scaling="density"
    )


def dominant_peaks(
    freqs: np.ndarray,
    amps: np.ndarray,
    n: int = 5,
    min_separation_hz: float = 0.0,
    fmin: float = 0.0,
    fmax: float = math.inf,
    rel_height: float = 0.01,
) -> list[tuple[float, float]]:
    """The strongest local maxima of a spectrum, strongest first.

    Parameters
    ----------
    freqs, amps : array_like
        A spectrum, e.g. from :func:`amplitude_spectrum`.
    n : int, optional
        At most this many peaks.
    min_separation_hz : float, optional
        Peaks closer than this to a stronger one are dropped (keep it above the window's
        main-lobe half width, about two bins for Hann, so a lobe is not counted twice).
    fmin, fmax : float, optional
        Only peaks with ``fmin <= f <= fmax``, Hz (use ``fmin`` to skip the leakage of a
        removed trend near 0 Hz).
    rel_height : float, optional
        Only peaks above this fraction of the strongest one.

    Returns
    -------
    list of (float, float)
        ``(frequency_hz, amplitude)`` pairs, strongest first.
    """
    freqs = np.asarray(freqs, dtype=float)
    amps = np.asarray(amps, dtype=float)
    if freqs.size < 3:
        return []
    df = float(freqs[1] - freqs[0])
    distance = max(1, int(math.ceil(min_separation_hz / df))) if df > 0 else 1
    band = (freqs >= fmin) & (freqs <= fmax)
    masked = np.where(band, amps, 0.0)
    idx = _local_maxima(masked)
    idx = idx[band[idx]]
    if idx.size == 0:
        return []
    # find_peaks' distance rule: strongest first, a peak closer than `distance` bins to a
    # stronger kept one is dropped; the n strongest kept are the first n so found.
    floor = rel_height * float(masked[idx].max())
    kept: list[int] = []
    for i in idx[np.argsort(masked[idx], kind="stable")[::-1]]:
        if len(kept) == n or masked[i] < floor:
            break
        if all(abs(int(i) - j) >= distance for j in kept):
            kept.append(int(i))
    return [(float(freqs[i]), float(amps[i])) for i in kept]


def _local_maxima(x: np.ndarray) -> np.ndarray:
    """Indices of the local maxima of ``x`` as ``scipy.signal.find_peaks`` finds them: a rise
    then a fall, the middle (rounded down) of a flat top; not at the ends."""
    change = np.nonzero(np.diff(x))[0]  # x[i] != x[i + 1]
    if change.size < 2:
        return np.empty(0, dtype=np.int64)
    rise = np.diff(x)[change] > 0
    top = rise[:-1] & ~rise[1:]
    left = change[:-1][top] + 1
    right = change[1:][top]
    return (left + right) // 2


def _highest_frequency(e: dict) -> float | None:
    """The highest frequency (Hz) an excitation puts in, where it has one: the fundamental of
    periodic ones, the top of a sweep, a multisine or a noise band."""
    kind = e.get("kind")
    if kind in ("sine", "rectangle", "triangle"):
        return float(e["frequency"])
    if kind == "multisine":
        return float(max(e["frequencies"]))
    if kind == "sweep":
        return float(max(e["f_start"], e["f_stop"]))
    if kind == "noise":
        return float(e["band"][1])
    return None


def aliased_excitations(
    excitations, sample_rate_hz: float, window: tuple[float, float]
) -> list[str]:
    """Why a spectrum of the recorded signals would lie: the excitations acting in ``window``
    (s) whose frequency is at or above the Nyquist frequency of the recording (half of
    ``sample_rate_hz``, the rate ``1/(record.every · time.sample_time)``). Such a frequency
    folds to ``|f − k·fs|`` (a 9 Hz sine recorded at 8 Hz shows at 1 Hz).

    Returns
    -------
    list of str
        One line per aliased excitation (empty if none).
    """
    nyquist = 0.5 * sample_rate_hz
    out = []
    for i, e in enumerate(excitations):
        f = _highest_frequency(e)
        start, stop = float(e.get("start", -math.inf)), float(e.get("stop", math.inf))
        if f is None or start > window[1] or stop < window[0] or f < nyquist:
            continue
        folded = abs(f - sample_rate_hz * round(f / sample_rate_hz))
        out.append(
            f"record.every: the recording at {sample_rate_hz:.4g} Hz cannot show "
            f"excitation[{i}] at {f:.4g} Hz (above the Nyquist frequency {nyquist:.4g} Hz; it "
            f"would appear at {folded:.4g} Hz): record more often for a spectrum"
        )
    return out
