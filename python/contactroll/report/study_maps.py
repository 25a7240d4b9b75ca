"""Maps of a study (``contactroll report DIR`` on a study folder): every metric over the
first two varied parameters as a heat map (a grid) or coloured points with filled contours
(sampled cases), one panel per value of the other parameters, with the bouncing boundary
drawn where the study collected ``bouncing``; lines over one parameter. Written as PNGs
and ``study.html`` into the folder, each file atomically."""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

import numpy as np

__all__ = ["study_map", "write_study_report", "STUDY_REPORT", "map_columns"]

STUDY_REPORT = "study.html"
MAPS = "maps"
_NOT_METRICS = {"index", "case", "status", "error", "wall_time_s"}


def map_columns(table, parameters: list[str]) -> list[str]:
    """The numeric metric columns of a study table (what can be mapped)."""
    out = []
    for c in table.columns:
        if c in _NOT_METRICS or c in parameters:
            continue
        values = table[c].dropna()
        if len(values) and (values.dtype.kind in "fiub" or str(values.dtype) == "boolean"):
            out.append(c)
    return out


def _label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit and unit != "1" else name


def study_map(table, metric: str, x: str, y: str | None = None, units: dict | None = None):
    """A figure of ``metric`` over parameter ``x`` (lines, one per value of the other
    parameters) or over ``x`` and ``y`` (a panel per value of the others).

    Parameters
    ----------
    table : pandas.DataFrame
        ``study.parquet`` (only the rows with status ``ok`` are drawn).
    metric, x, y : str
        Column names: a metric and one or two varied parameters.
    units : dict, optional
        Parameter name → SI unit, for the axis labels.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    units = units or {}
    ok = table[table["status"] == "ok"]
    others = [c for c in _parameters(table) if c not in (x, y)]
    groups = list(ok.groupby(others, sort=True)) if others else [((), ok)]
    if y is None:
        fig, ax = plt.subplots(figsize=(7.5, 4.5))
        for key, part in groups:
            part = part.sort_values(x)
            label = _facet_label(others, key, units) or None
            ax.plot(part[x], part[metric].astype(float), marker="o", ms=3, label=label)
        ax.set_xlabel(_label(x, units.get(x, "")))
        ax.set_ylabel(metric)
        ax.grid(alpha=0.3)
        if len(groups) > 1:
            ax.legend(fontsize=7)
        fig.tight_layout()
        return fig
    n = len(groups)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.8 * rows), squeeze=False)
    values = ok[metric].astype(float)
    lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
    for ax, (key, part) in zip(axes.flat, groups, strict=False):
        xs, ys = np.sort(part[x].unique()), np.sort(part[y].unique())
        z = part[metric].astype(float).to_numpy()
        grid = len(xs) * len(ys) == len(part) and len(xs) > 1 and len(ys) > 1
        if grid:
            pivot = part.pivot_table(index=y, columns=x, values=metric, aggfunc="first")
            zz = pivot.to_numpy(dtype=float)
            mesh = ax.pcolormesh(xs, ys, zz, shading="nearest", vmin=lo, vmax=hi, cmap="viridis")
            if "bouncing" in part.columns and metric != "bouncing":
                b = part.pivot_table(index=y, columns=x, values="bouncing", aggfunc="first")
                bb = b.to_numpy(dtype=float)
                if np.nanmin(bb) < 0.5 < np.nanmax(bb):
                    ax.contour(xs, ys, bb, levels=[0.5], colors="w", linewidths=1.5)
        else:
            mesh = ax.scatter(part[x], part[y], c=z, vmin=lo, vmax=hi, cmap="viridis", s=18)
            if len(part) >= 6 and np.ptp(z[np.isfinite(z)] if np.isfinite(z).any() else [0]) > 0:
                try:
                    ax.tricontour(part[x], part[y], z, levels=6, colors="k", linewidths=0.5)
                except (ValueError, RuntimeError):
                    pass  # degenerate triangulation: the points stand alone
        if _log_spaced(xs):
            ax.set_xscale("log")
        if _log_spaced(ys):
            ax.set_yscale("log")
        ax.set_xlabel(_label(x, units.get(x, "")))
        ax.set_ylabel(_label(y, units.get(y, "")))
        ax.set_title(_facet_label(others, key, units) or metric, fontsize=9)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.colorbar(mesh, ax=axes.ravel().tolist(), label=metric, shrink=0.9)
    fig.suptitle(
        f"{metric} over {x} × {y}"
        + (
            " (white: bouncing boundary)"
            if "bouncing" in ok.columns and metric != "bouncing"
            else ""
        ),
        fontsize=10,
    )
    return fig


def _log_spaced(v: np.ndarray) -> bool:
    v = np.asarray(v, dtype=float)
    if v.size < 3 or np.any(v <= 0):
        return False
    r = v[1:] / v[:-1]
    return bool(np.allclose(r, r[0], rtol=1e-6) and r[0] > 1.2)


def _facet_label(names, key, units) -> str:
    key = key if isinstance(key, tuple) else (key,)
    return ", ".join(
        f"{n} = {v:.4g} {units.get(n, '')}".strip() for n, v in zip(names, key, strict=False)
    )


def _parameters(table) -> list[str]:
    return list(table.attrs.get("parameters", []))


def write_study_report(folder: str | Path) -> Path:
    """Draw the maps of every metric of the study in ``folder`` and write ``study.html``.

    Returns
    -------
    Path
        ``study.html``.
    """
    import pandas as pd

    from ..analysis.plots_transfer_modal import figure_png
    from ..study.store import STUDY_JSON, TABLE, write_atomic

    folder = Path(folder)
    info = json.loads((folder / STUDY_JSON).read_text(encoding="utf-8"))
    table = pd.read_parquet(folder / TABLE)
    parameters = [p["name"] for p in info["study"]["parameters"]]
    units = {p["name"]: p["unit"] for p in info["study"]["parameters"]}
    table.attrs["parameters"] = parameters
    varied = [p for p in parameters if table[p].nunique() > 1]
    table.attrs["parameters"] = varied or parameters
    x = (varied or parameters)[0]
    y = varied[1] if len(varied) > 1 else None
    (folder / MAPS).mkdir(exist_ok=True)
    figures = []
    for metric in map_columns(table, parameters):
        if table.loc[table["status"] == "ok", metric].dropna().empty:
            continue
        png = figure_png(study_map(table, metric, x, y, units))
        name = f"{MAPS}/{_file_name(metric)}.png"
        write_atomic(folder / name, png)
        figures.append((metric, name))
    counts = table["status"].value_counts().to_dict()
    rows = "".join(
        f"<tr><td>{html.escape(p['name'])}</td><td>{html.escape(p['unit'])}</td>"
        f"<td>{html.escape(_values(p))}</td></tr>"
        for p in info["study"]["parameters"]
    )
    failed = table[table["status"] != "ok"][["case", "status", "error"]].head(50)
    failures = "".join(
        f"<tr><td>{html.escape(str(r.case))}</td><td>{html.escape(str(r.status))}</td>"
        f"<td>{html.escape(str(r.error))}</td></tr>"
        for r in failed.itertuples()
    )
    body = (
        f"<h1>Study {html.escape(info['study']['name'])}</h1>"
        f"<p>{html.escape(info['study'].get('description', ''))}</p>"
        f"<p>{len(table)} cases: {html.escape(', '.join(f'{v} {k}' for k, v in counts.items()))}; "
        f"base scenario {html.escape(info['study']['scenario'])}; "
        f"sampling {html.escape(info['study']['sampling']['kind'])}; "
        f"ran on {html.escape(str(info.get('where', '')))} in "
        f"{float(info.get('wall_time_s', math.nan)):.1f} s.</p>"
        f"<table><tr><th>parameter</th><th>unit</th><th>values</th></tr>{rows}</table>"
        + "".join(
            f"<h2>{html.escape(m)}</h2><img src='{html.escape(n)}' alt='{html.escape(m)}'>"
            for m, n in figures
        )
        + (
            f"<h2>Cases not ok</h2><table><tr><th>case</th><th>status</th><th>error</th></tr>"
            f"{failures}</table>"
            if failures
            else ""
        )
    )
    page = (
        "<!doctype html><html><head><meta charset='utf-8'><title>study "
        f"{html.escape(info['study']['name'])}</title><style>body{{font-family:sans-serif;"
        "max-width:1100px;margin:auto}td,th{padding:2px 8px;text-align:left}"
        f"img{{max-width:100%}}</style></head><body>{body}</body></html>"
    )
    out = folder / STUDY_REPORT
    write_atomic(out, page)
    return out


def _values(p: dict) -> str:
    if p.get("values") is not None:
        v = p["values"]
        shown = ", ".join(f"{x:.4g}" if isinstance(x, float) else str(x) for x in v[:8])
        return shown + (f", … ({len(v)} values)" if len(v) > 8 else "")
    return f"{p['from']:.4g} to {p['to']:.4g} ({p['spacing']})"


def _file_name(metric: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in metric)
