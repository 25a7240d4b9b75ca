"""``contactroll analyse modal`` on a distributed scenario: the eigenfrequencies and damping
ratios of the reduced winder with the whole line closed and the drives' damping as ideal
velocity feedback, each mode labelled **in-phase** (its shape along the width symmetric about
the middle: the nodes move together, as the paper found) or **rocking** (antisymmetric: the ends
move against each other), with its shape drawn for both rolls."""

from __future__ import annotations

import math

import numpy as np

from ..scenario import Scenario
from .jobs import Analysis
from .plots_transfer_modal import figure_png
from .transfer import analysis_time

__all__ = ["mode_label", "distributed_modes", "modal"]

#: Modes drawn and listed in the summary, lowest first.
DRAWN = 8


def mode_label(contact_roll: np.ndarray, mill_roll: np.ndarray) -> str:
    """``"in-phase"`` if the shape (both rolls, real) is closer to symmetric about the middle
    of the width than to antisymmetric, else ``"rocking"``."""
    s = np.concatenate([contact_roll, mill_roll])
    mirror = np.concatenate([contact_roll[::-1], mill_roll[::-1]])
    return "in-phase" if np.linalg.norm(s + mirror) >= np.linalg.norm(s - mirror) else "rocking"


def _real_shape(z: np.ndarray) -> np.ndarray:
    """A complex mode shape turned real: rotated so its largest component is real and
    positive, scaled to a largest magnitude of 1."""
    k = int(np.argmax(np.abs(z)))
    if abs(z[k]) == 0:
        return np.zeros(len(z))
    x = (z * np.conj(z[k]) / abs(z[k])).real
    return x / np.max(np.abs(x))


def distributed_modes(scenario: Scenario, t: float | None = None) -> list[dict]:
    """The modes of the distributed winder at winding time ``t`` (default the analysis time),
    lowest first: ``frequency_hz`` (damped), ``damping_ratio``, ``label``, ``y_m`` and the
    shapes ``contact_roll``, ``mill_roll`` at the nodes (both scaled together)."""
    from ..simulate import compile_scenario

    if scenario.model != "distributed":
        raise ValueError(f"model: '{scenario.model}' is not distributed")
    t = analysis_time(scenario) if t is None else float(t)
    sim = compile_scenario(scenario)
    a = np.asarray(sim.linearised(t, True))
    rows = sim.node_rows()
    contact, mill = np.asarray(rows["contact_roll"]), np.asarray(rows["mill_roll"])
    r = a.shape[0] // 2
    lam, vectors = np.linalg.eig(a)
    scale = max(1.0, float(np.max(np.abs(lam))))
    out = []
    for k in np.argsort(np.abs(lam)):
        if not lam[k].imag > 1e-9 * scale:
            continue
        q = vectors[:r, k]
        n = contact.shape[0]
        shape = _real_shape(np.concatenate([contact @ q, mill @ q]))
        c, m = shape[:n], shape[n:]
        out.append(
            {
                "frequency_hz": float(lam[k].imag / (2 * math.pi)),
                "damping_ratio": float(-lam[k].real / abs(lam[k])),
                "label": mode_label(c, m),
                "y_m": list(map(float, rows["y"])),
                "contact_roll": c.tolist(),
                "mill_roll": m.tolist(),
            }
        )
    return out


def _figure(modes: list[dict]):
    import matplotlib.pyplot as plt

    shown = modes[:DRAWN]
    cols = 2
    rows = max(1, math.ceil(len(shown) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(8.0, 1.9 * rows + 0.6), sharex=True)
    axes = np.atleast_1d(axes).ravel()
    for ax, mode in zip(axes, shown, strict=False):
        y = mode["y_m"]
        ax.plot(y, mode["contact_roll"], "-", label="contact roll")
        ax.plot(y, mode["mill_roll"], "--", label="mill roll")
        ax.axhline(0, color="0.7", lw=0.6)
        ax.set_title(
            f"{mode['frequency_hz']:.2f} Hz, ζ = {100 * mode['damping_ratio']:.2f} %, "
            f"{mode['label']}",
            fontsize=9,
        )
        ax.set_ylim(-1.1, 1.1)
    for ax in axes[len(shown) :]:
        ax.set_visible(False)
    axes[0].legend(fontsize=7)
    for ax in axes[-cols:]:
        ax.set_xlabel("y (m), tending side at 0")
    fig.tight_layout()
    return fig


def modal(scenario: Scenario) -> Analysis:
    """The distributed modal analysis as an :class:`Analysis` (``modal.json``, shapes)."""
    t = analysis_time(scenario)
    modes = distributed_modes(scenario, t)
    numbers = {"time_s": t, "model": "distributed", "modes": modes}
    summary = [
        (
            f"{m['label']} mode at t = {t:g} s",
            f"{m['frequency_hz']:.3f} Hz, ζ = {100 * m['damping_ratio']:.2f} %",
        )
        for m in modes[:DRAWN]
    ]
    png = figure_png(_figure(modes))
    return Analysis(
        "modal",
        numbers,
        [("mode_shapes.png", "Mode shapes along the width (in-phase and rocking)", png)],
        summary,
    )
