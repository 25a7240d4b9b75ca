"""Two numerical kernels of the damping-loop analysis, in numpy only.

Every ``contactroll simulate`` puts the damping loop's margins into its summary
(:func:`contactroll.simulate.damping_loop_summary`); with scipy's ``expm`` and ``brentq`` that
costs importing scipy.linalg and scipy.optimize, about 0.3 s, more than the default run itself.
Both kernels are small for a 10×10 matrix and a scalar root.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["expm", "bracketed_root"]

_EPS = float(np.finfo(float).eps)


def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential ``e^A`` by scaling and squaring with a Taylor series (Moler and Van
    Loan, "Nineteen dubious ways", method 3): ``e^A = (e^{A/2^s})^{2^s}`` with ``‖A/2^s‖₁ ≤
    1/2``, where the series reaches round-off within 20 terms (0.5²⁰/20! ≈ 4e-25).
    """
    a = np.asarray(a, dtype=float)
    n = a.shape[0]
    norm = float(np.linalg.norm(a, 1)) if a.size else 0.0
    if not math.isfinite(norm):
        raise ValueError("expm: the matrix has non-finite entries")
    s = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    x = a / 2.0**s
    result = np.eye(n)
    term = np.eye(n)
    for k in range(1, 30):
        term = term @ x / k
        result = result + term
        if np.max(np.abs(term)) <= _EPS * np.max(np.abs(result)):
            break
    for _ in range(s):
        result = result @ result
    return result


def bracketed_root(
    fun: Callable[[float], float],
    a: float,
    b: float,
    xtol: float = 1e-12,
    rtol: float = 4 * _EPS,
    maxiter: int = 200,
) -> float:
    """A root of ``fun`` in ``[a, b]`` where ``fun(a)`` and ``fun(b)`` differ in sign, to
    ``|x − root| ≤ xtol + rtol·|x|``, by regula falsi with the Illinois rule (the end that
    stays has its value halved, so both ends close in; superlinear, order ≈ 1.44).

    Raises
    ------
    ValueError
        If ``fun(a)`` and ``fun(b)`` have the same sign (as ``scipy.optimize.brentq``).
    RuntimeError
        If ``maxiter`` evaluations do not reach the tolerance.
    """
    a, b = (float(a), float(b)) if a <= b else (float(b), float(a))
    fa, fb = float(fun(a)), float(fun(b))
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if math.copysign(1.0, fa) == math.copysign(1.0, fb):
        raise ValueError(f"f(a) = {fa!r} and f(b) = {fb!r} must have different signs")
    kept = 0  # +1: b was kept in the last step, −1: a was
    for _ in range(maxiter):
        c = b - fb * (b - a) / (fb - fa)
        if not a < c < b:
            c = 0.5 * (a + b)
        fc = float(fun(c))
        if fc == 0.0:
            return c
        if math.copysign(1.0, fc) == math.copysign(1.0, fa):
            a, fa = c, fc
            if kept == 1:
                fb *= 0.5
            kept = 1
        else:
            b, fb = c, fc
            if kept == -1:
                fa *= 0.5
            kept = -1
        if b - a <= xtol + rtol * abs(c):
            return 0.5 * (a + b)
    raise RuntimeError(f"no root to {xtol:g} in {maxiter} evaluations in [{a!r}, {b!r}]")
