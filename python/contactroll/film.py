"""The wound film in the nip: stiffness and damping tables over the wound-roll radius from a
stack-test stress–strain law (docs/paper-winder.md §4–5).

Stack test (Pfeiffer): ``σ = K1·(exp(K2·ε) − 1)``, radial modulus ``E_r = K2·(σ + K1)``. The
outer wound layers act as a Winkler layer of modulus ``k_f = E_r/H`` (H the effective
compressed depth) under a cylinder of ``R_eff = R_W·R_CW/(R_W + R_CW)`` loaded with the line
load ``q = F/w``; the contact half width is ``a = (3·q·R_eff/(2·k_f))^(1/3)`` with ``E_r`` at
the mean contact pressure ``q/(2a)`` (fixed point), and the tangent stiffness is
``C_CW = w·E_r·2a/H``. Damping from a loss factor at a reference frequency:
``b_CW = η·C_CW/(2π·f_ref)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "StackTest",
    "MATERIALS",
    "material_law",
    "custom_law",
    "stack_stress",
    "radial_modulus",
    "nip_contact",
    "nip_table",
]


@dataclass(frozen=True)
class StackTest:
    """Stack-test law and loss of one film material (SI)."""

    k1: float  # Pa
    k2: float  # 1
    loss_factor: float  # 1, η of the wound film
    loss_reference_hz: float  # Hz, where the equivalent viscous damping matches η
    depth: float  # m, effective compressed depth H (calibrated, docs/paper-winder.md §4)
    source: str
    density: float | None = None  # kg/m³, of the film (winding.film_density's default)


# The effective depth H is a calibration of the nip model, not a material constant: the PET
# value makes the paper winder have 8.5/13.5 Hz at half diameter (docs/paper-winder.md §4).
# The other films keep it until a winder of theirs is calibrated.
_PAPER_WINDER_DEPTH = 0.0613122
_ESTIMATE = "order-of-magnitude estimate, docs/scenario-format.md (Film materials)"

# PET: order-of-magnitude stack-test constants for a smooth film stack, depth calibrated so the
# paper winder has 8.5/13.5 Hz at half diameter (docs/paper-winder.md §3–4). Replace with a
# measured stack test when at hand. The others: order-of-magnitude estimates, documented in
# docs/scenario-format.md with what each rests on; densities are handbook values.
MATERIALS: dict[str, StackTest] = {
    "PET": StackTest(
        k1=2.0e3,
        k2=150.0,
        loss_factor=0.04,
        loss_reference_hz=10.0,
        depth=_PAPER_WINDER_DEPTH,
        source="docs/paper-winder.md §4-5",
        density=1390.0,
    ),
    "BOPP": StackTest(1.5e3, 120.0, 0.05, 10.0, _PAPER_WINDER_DEPTH, _ESTIMATE, 905.0),
    "PP": StackTest(1.5e3, 100.0, 0.06, 10.0, _PAPER_WINDER_DEPTH, _ESTIMATE, 900.0),
    "PE": StackTest(1.0e3, 80.0, 0.08, 10.0, _PAPER_WINDER_DEPTH, _ESTIMATE, 920.0),
    "PA": StackTest(2.0e3, 130.0, 0.05, 10.0, _PAPER_WINDER_DEPTH, _ESTIMATE, 1140.0),
    "PAPER": StackTest(1.0e4, 50.0, 0.08, 10.0, _PAPER_WINDER_DEPTH, _ESTIMATE, 800.0),
}


def material_law(name: str) -> StackTest:
    """The stack-test law of a named film, the name in any case (``"pet"`` is PET).

    Raises
    ------
    KeyError
        For an unknown name, with the known ones.
    """
    key = name.upper() if isinstance(name, str) else name
    if key not in MATERIALS:
        raise KeyError(f"{name!r} is not one of {', '.join(MATERIALS)}")
    return MATERIALS[key]


def custom_law(
    base: StackTest | None,
    *,
    k1: float | None = None,
    k2: float | None = None,
    loss_factor: float | None = None,
    loss_reference_hz: float | None = None,
) -> StackTest:
    """A stack-test law from a user's constants, the missing ones taken from ``base`` (a
    named material) or, without one, the paper winder's loss (η 0.04 at 10 Hz) and depth.

    Raises
    ------
    ValueError
        Without a base and without both ``k1`` and ``k2``.
    """
    if base is None:
        if k1 is None or k2 is None:
            raise ValueError("a stack test needs both k1 and k2 (or a named material)")
        base = StackTest(k1, k2, 0.04, 10.0, _PAPER_WINDER_DEPTH, "user's stack test")
    return StackTest(
        k1=base.k1 if k1 is None else float(k1),
        k2=base.k2 if k2 is None else float(k2),
        loss_factor=base.loss_factor if loss_factor is None else float(loss_factor),
        loss_reference_hz=(
            base.loss_reference_hz if loss_reference_hz is None else float(loss_reference_hz)
        ),
        depth=base.depth,
        source=base.source if (k1, k2) == (None, None) else "user's stack test",
        density=base.density,
    )


def stack_stress(strain, law: StackTest):
    """Stack-test stress σ (Pa) at radial strain ε."""
    return law.k1 * np.expm1(law.k2 * np.asarray(strain, dtype=float))


def radial_modulus(stress, law: StackTest):
    """Radial (stack) modulus E_r = dσ/dε (Pa) at radial stress σ (Pa)."""
    return law.k2 * (np.asarray(stress, dtype=float) + law.k1)


def nip_contact(line_load: float, r_eff: float, law: StackTest, depth: float):
    """Cylinder on a Winkler layer of wound film: (half width a (m), mean pressure p (Pa),
    E_r (Pa), tangent stiffness per unit width (N/m²))."""
    a = 0.01
    for _ in range(200):
        p = line_load / (2.0 * a)
        kf = float(radial_modulus(p, law)) / depth
        a_new = (1.5 * line_load * r_eff / kf) ** (1.0 / 3.0)
        if abs(a_new - a) < 1e-13:
            break
        a = 0.5 * (a + a_new)
    p = line_load / (2.0 * a)
    er = float(radial_modulus(p, law))
    return a, p, er, 2.0 * er / depth * a


def nip_table(
    material: str | StackTest,
    radii,
    *,
    width: float,
    contact_roll_radius: float,
    pressing_force: float,
    depth: float | None = None,
) -> tuple[list[float], list[float], list[float]]:
    """Nip stiffness (N/m) and damping (N·s/m) tables over the wound-roll radii (m).

    Raises
    ------
    KeyError
        For an unknown material name (any case).
    ValueError
        For a non-positive pressing force, width or depth.
    """
    law = material if isinstance(material, StackTest) else material_law(material)
    depth = law.depth if depth is None else float(depth)
    if not (pressing_force > 0 and width > 0 and depth > 0):
        raise ValueError("pressing force, width and depth must be > 0")
    q = pressing_force / width
    stiffness, damping = [], []
    for r in radii:
        r_eff = r * contact_roll_radius / (r + contact_roll_radius)
        k = width * nip_contact(q, r_eff, law, depth)[3]
        stiffness.append(k)
        damping.append(law.loss_factor * k / (2.0 * math.pi * law.loss_reference_hz))
    return [float(r) for r in radii], stiffness, damping
