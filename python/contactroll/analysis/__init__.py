"""Analyses of a :class:`~contactroll.result.Result`: spectra (more to come: transfer
functions, modal analysis over the winding, stability limit, operating range)."""

from .spectrum import amplitude_spectrum, dominant_peaks, welch_psd

__all__ = ["amplitude_spectrum", "dominant_peaks", "welch_psd"]
