"""Analyses of a scenario or a result (docs/analyses.md): spectra, transfer functions, modes
over the winding, stability of the sampled damping loop, operating range, tuning and vibration
reduction. ``contactroll analyse ...`` runs them from the command line (:mod:`.jobs`).

The functions are imported lazily (``contactroll.analysis.margins`` loads ``.stability`` on
first use): the summary of every run needs the spectrum, not the rest.
"""

from importlib import import_module

from .spectrum import amplitude_spectrum, dominant_peaks, welch_psd

_LAZY = {
    "crossings": "modal",
    "modal_over_winding": "modal",
    "modes_at": "modal",
    "revolution_frequency": "modal",
    "damping_grid": "operating_range",
    "film_stack_range": "operating_range",
    "frequency_grid": "operating_range",
    "max_amplitude_without_bouncing": "operating_range",
    "min_damping_for_contact": "operating_range",
    "operating_range_map": "operating_range",
    "steady_threshold": "operating_range",
    "damping_for_reduction": "reduction",
    "vibration_reduction": "reduction",
    "critical_damping_constant": "stability",
    "critical_damping_constant_table": "stability",
    "margins": "stability",
    "sampled_loop": "stability",
    "estimate_frf": "transfer",
    "linear_frf": "transfer",
    "recommend_damping_constant": "tuning",
}

__all__ = ["amplitude_spectrum", "dominant_peaks", "welch_psd", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
