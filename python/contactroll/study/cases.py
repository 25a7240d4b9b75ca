"""The cases of a study: every combination of the parameters' values (``grid``), the i-th
value of each (``list``), or ``samples`` points of the parameters' ranges drawn as a Latin
hypercube or at random from a seed (the same seed gives the same cases)."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from .spec import Study, StudyParameter

__all__ = ["study_cases", "case_id", "case_threads"]


def case_id(index: int) -> str:
    """The name of case ``index`` in the study folder (``case-000042``)."""
    return f"case-{index:06d}"


def case_threads(study: Study) -> int:
    """The most threads one case of the study splits its run over (``time.threads``, the
    base scenario's or the values a parameter gives it; 0: all cores)."""
    asked = [study.scenario.time.threads]
    for p in study.parameters:
        if p.name == "time.threads":
            asked += list(p.values) if p.values is not None else [p.low, p.high]
    threads = [int(t) for t in asked if t is not None]
    return 0 if 0 in threads else max(threads)


def _from_unit(p: StudyParameter, u: np.ndarray) -> list[float]:
    """Points u ∈ [0, 1) mapped onto the parameter's range (linear or log)."""
    if p.spacing == "log":
        x = p.low * (p.high / p.low) ** u
    else:
        x = p.low + (p.high - p.low) * u
    return [float(v) for v in x]


def study_cases(study: Study) -> list[dict[str, Any]]:
    """The parameter values (SI) of every case, in case order."""
    params = study.parameters
    names = [p.name for p in params]
    if study.sampling == "grid":
        return [
            dict(zip(names, combo, strict=True))
            for combo in itertools.product(*(p.values for p in params))
        ]
    if study.sampling == "list":
        return [
            dict(zip(names, combo, strict=True))
            for combo in zip(*(p.values for p in params), strict=True)
        ]
    n, d = int(study.samples), len(params)
    if study.sampling == "latin_hypercube":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=d, seed=np.random.default_rng(study.seed)).random(n)
    else:
        u = np.random.default_rng(study.seed).random((n, d))
    columns = [_from_unit(p, u[:, j]) for j, p in enumerate(params)]
    return [dict(zip(names, row, strict=True)) for row in zip(*columns, strict=True)]
