"""Spectra are amplitude-correct: a sine of amplitude A shows a peak of A."""

import numpy as np
import pytest

from contactroll.analysis.spectrum import (
    amplitude_spectrum,
    dominant_peaks,
    sample_rate,
    welch_psd,
)

FS = 2000.0
T = np.arange(0.0, 4.0, 1.0 / FS)  # the paper's 4 s analysis window: 0.25 Hz bins


def multisine(components, trend=0.0):
    x = trend * T
    for f, a, phi in components:
        x = x + a * np.sin(2 * np.pi * f * T + phi)
    return x


def test_on_bin_multisine_recovers_amplitudes_and_frequencies_with_hann():
    comps = [(8.5, 0.3e-3, 0.1), (10.0, 1.0e-3, 1.2), (13.5, 0.5e-3, -0.7)]
    f, a = amplitude_spectrum(T, multisine(comps, trend=1e-4))  # the retreat is detrended
    df = f[1] - f[0]
    peaks = dominant_peaks(f, a, n=3, min_separation_hz=3 * df, fmin=2 * df)
    assert [p[0] for p in peaks] == pytest.approx([10.0, 13.5, 8.5], abs=df)
    for (_, ap), (_, ac, _) in zip(peaks, sorted(comps, key=lambda c: -c[1]), strict=True):
        assert ap == pytest.approx(ac, rel=0.01)


def test_off_bin_multisine_amplitudes_within_one_percent_with_flattop():
    comps = [(7.13, 2.0, 0.0), (21.61, 1.0, 0.5), (40.37, 0.5, 2.0)]
    f, a = amplitude_spectrum(T, multisine(comps), window="flattop")
    df = f[1] - f[0]
    peaks = dominant_peaks(f, a, n=3, min_separation_hz=2.0, fmin=1.0)
    for (fp, ap), (fc, ac, _) in zip(peaks, comps, strict=True):
        assert abs(fp - fc) <= df
        assert ap == pytest.approx(ac, rel=0.01)


def test_dc_is_not_doubled():
    f, a = amplitude_spectrum(T, np.full_like(T, 3.0), window="boxcar", detrend=False)
    assert a[0] == pytest.approx(3.0)


def test_welch_psd_integrates_to_the_variance():
    rng = np.random.default_rng(1)
    x = rng.normal(0.0, 2.0, T.size)
    f, p = welch_psd(T, x, nperseg=1024)
    assert np.trapezoid(p, f) == pytest.approx(np.var(x), rel=0.05)


def test_non_uniform_sampling_is_refused():
    t = np.concatenate([T[:100], T[200:300]])
    with pytest.raises(ValueError, match="not uniformly spaced"):
        sample_rate(t)


def test_dominant_peaks_respects_separation_and_threshold():
    f = np.arange(0.0, 50.0, 0.25)
    a = np.zeros_like(f)
    a[40], a[41], a[60], a[100] = 1.0, 0.0, 0.5, 0.001  # 10 Hz, 15 Hz, and a tiny 25 Hz
    a[42] = 0.9  # a side lobe 0.5 Hz from the main peak
    peaks = dominant_peaks(f, a, n=5, min_separation_hz=1.0, rel_height=0.01)
    assert [p[0] for p in peaks] == [10.0, 15.0]


def test_the_numpy_hann_spectrum_and_its_peaks_equal_scipy_signal():
    import math

    from scipy import signal

    rng = np.random.default_rng(3)
    for n, nfft in ((4001, None), (4096, 5000), (17, None)):
        t = np.arange(n) * 1e-3
        x = rng.standard_normal(n) + 3 * np.sin(2 * np.pi * 97.0 * t) + 1e-2 * t
        for detrend in ("linear", "constant", False):
            f, a = amplitude_spectrum(t, x, detrend=detrend, nfft=nfft)
            f_ref, p = signal.periodogram(
                x, fs=1e3, window="hann", nfft=nfft, detrend=detrend, scaling="spectrum"
            )
            a_ref = np.sqrt(p)
            m = n if nfft is None else nfft
            a_ref[1 : a_ref.size if m % 2 else a_ref.size - 1] *= math.sqrt(2.0)
            np.testing.assert_allclose(f, f_ref)
            np.testing.assert_allclose(a, a_ref, rtol=1e-9, atol=1e-12 * a_ref.max())
    for _ in range(200):
        x = np.abs(rng.standard_normal(int(rng.integers(3, 400))))
        x[rng.integers(0, x.size, x.size // 5)] = 0.5  # flat tops
        ref, _ = signal.find_peaks(x)
        from contactroll.analysis.spectrum import _local_maxima

        np.testing.assert_array_equal(_local_maxima(x), ref)
        x += 1e-9 * rng.standard_normal(x.size)  # no ties: the order is defined
        f = np.arange(x.size) * 0.1
        for sep in (0.0, 0.35, 3.0):
            idx, _ = signal.find_peaks(x, distance=max(1, math.ceil(sep / 0.1 - 1e-9)))
            idx = idx[x[idx] >= 0.01 * x[idx].max()] if idx.size else idx
            want = [(float(f[i]), float(x[i])) for i in idx[np.argsort(x[idx])[::-1]][:4]]
            assert dominant_peaks(f, x, n=4, min_separation_hz=sep) == want


@pytest.mark.parametrize("n", [1, 2, 3, 10, 32001])
def test_median_equals_numpy_s_without_importing_numpy_ma(n):
    """The summary's and the report's median (sample steps) is np.median's value; it does
    not load numpy.ma (np.median's NaN check does: 10 ms of every run)."""
    import subprocess
    import sys

    from contactroll.analysis.spectrum import median

    x = np.random.default_rng(n).normal(size=n) * 1e-4
    assert median(x) == float(np.median(x))
    code = (
        "import sys, numpy as np\n"
        "from contactroll.analysis.spectrum import median, sample_rate\n"
        "sample_rate(np.arange(1000) * 125e-6); median(np.arange(5.0))\n"
        "print('numpy.ma' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
