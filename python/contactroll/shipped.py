"""The shipped scenarios: the TOML files a name like ``paper-winder`` stands for, the same for
the CLI (``contactroll simulate paper-winder``) and the API (``load_scenario("paper-winder")``)."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["UnknownScenario", "scenario_dirs", "shipped_scenarios", "scenario_path"]


class UnknownScenario(ValueError):
    """Neither a file nor a shipped name; ``str()`` is one line listing the shipped names."""


def scenario_dirs() -> list[Path]:
    """Where shipped scenarios are looked for: ``$CONTACTROLL_SCENARIOS`` (a path list),
    then the repository's ``scenarios/`` beside ``python/``."""
    dirs = []
    env = os.environ.get("CONTACTROLL_SCENARIOS")
    if env:
        dirs += [Path(p) for p in env.split(os.pathsep) if p]
    dirs.append(Path(__file__).resolve().parents[2] / "scenarios")
    return dirs


def shipped_scenarios() -> dict[str, Path]:
    """Shipped scenario names (file stems) to their files, first directory winning."""
    found: dict[str, Path] = {}
    for d in scenario_dirs():
        if d.is_dir():
            for f in sorted(d.glob("*.toml")):
                found.setdefault(f.stem, f)
    return found


def scenario_path(arg: str | os.PathLike[str]) -> Path:
    """A scenario argument as a file: an existing path, anything that looks like a path (a
    ``.toml`` suffix, a directory separator), or a shipped name like ``paper-winder``.

    Raises
    ------
    UnknownScenario
        For a bare name that is neither a file nor shipped.
    """
    p = Path(arg)
    text = os.fspath(arg)
    if p.exists() or p.suffix == ".toml" or os.sep in text or "/" in text:
        return p
    shipped = shipped_scenarios()
    if text in shipped:
        return shipped[text]
    names = ", ".join(shipped) or "none found"
    raise UnknownScenario(
        f"{text}: no such file and no shipped scenario of that name (shipped: {names})"
    )
