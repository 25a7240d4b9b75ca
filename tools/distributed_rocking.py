"""The figure and the numbers of docs/distributed.md, "Independent or coupled drives": the
shipped asymmetric scenario ``paper-winder-rocking`` (0.2 mm taper, the paper's 10 Hz sine and a
knock at y = 2 m) with independent drives against coupled drives with rocking damping.

Run ``python tools/distributed_rocking.py``: it prints the numbers and writes
``docs/figures/distributed-rocking.png``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from contactroll import load_scenario, simulate

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "independent drives (B_L/2 per end)": {},
    "coupled: common B_L + rocking damping 50 000 N·s/m": {
        "distributed.drives": "coupled",
        "distributed.rocking_damping": 50000.0,
    },
}
WINDOW = (3502.5, 3506.0)


def rocking(result) -> tuple[np.ndarray, np.ndarray]:
    """Times and the contact roll's rocking: half the difference of its end displacements."""
    c = result.nodes["contact_roll"]
    return result.nodes["t"], 0.5 * (c[:, 0] - c[:, -1])


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_r, ax_d, ax_q) = plt.subplots(3, 1, figsize=(8.0, 8.0))
    for label, changes in CASES.items():
        result = simulate(load_scenario("paper-winder-rocking").with_changes(changes))
        t, r = rocking(result)
        m = (t >= WINDOW[0]) & (t <= WINDOW[1])
        rms = np.sqrt(np.mean((r[m] - r[m].mean()) ** 2))
        w = (result.t >= WINDOW[0]) & (result.t <= WINDOW[1])
        delta = result.columns["delta"]
        q = result.nodes["line_load"][m]
        print(
            f"{label}: rocking RMS {1e6 * rms:.0f} µm, smallest gap {1e3 * delta[w].min():.3f} mm, "
            f"bouncing {result.summary['bouncing']}, line load {q.min():.0f}..{q.max():.0f} N/m, "
            f"open fraction max {result.columns['open_fraction'][w].max():.3f}"
        )
        ax_r.plot(t[m], 1e6 * r[m], lw=0.8, label=label)
        ax_d.plot(result.t[w], 1e3 * delta[w], lw=0.8, label=label)
        y = result.nodes["y"]
        ax_q.fill_between(y, q.min(axis=0), q.max(axis=0), alpha=0.35, label=label)
    ax_r.set_ylabel("rocking (µm)")
    ax_r.set_title("paper-winder-rocking: 10 Hz sine and a knock at y = 2 m, 0.2 mm taper")
    ax_r.legend(fontsize=8)
    ax_d.axhline(0.0, color="k", lw=0.6)
    ax_d.set_ylabel("smallest gap delta (mm)")
    ax_d.set_xlabel("t (s)")
    ax_q.set_xlabel("y (m), tending side at 0")
    ax_q.set_ylabel("line load range (N/m)")
    for ax in (ax_r, ax_d, ax_q):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    out = ROOT / "docs" / "figures" / "distributed-rocking.png"
    fig.savefig(out, dpi=80)
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
