"""The scalar root finder of the damping-loop analysis, without scipy.

Every ``contactroll simulate`` puts the damping loop's margins into its summary
(:func:`contactroll.simulate.damping_loop_summary`); ``scipy.optimize.brentq`` would cost
importing scipy.optimize (about 0.15 s, more than the default run itself). The matrix
exponential of the same analysis is the core's (``contactroll._core.expm``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["bracketed_root"]

_EPS = float(np.finfo(float).eps)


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
