"""docs/results.md explains every number a run writes: each key of summary.json (and the keys
inside its digests) and each recorded column with its unit."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import contactroll
from contactroll.signals import SIGNALS

DOC = Path(__file__).resolve().parents[2] / "docs" / "results.md"
# Per-signal dicts: their keys are the signal names, documented as columns.
PER_SIGNAL = {"peak", "peak_to_peak", "rms", "mean", "peak_dynamic", "rms_dynamic"}


def _documented_names(text: str) -> set[str]:
    return set(re.findall(r"`([A-Za-z_][A-Za-z0-9_]*)`", text))


@pytest.fixture(scope="module")
def document():
    s = contactroll.load_scenario(Path(__file__).parent / "data" / "small-winder.toml")
    return contactroll.simulate(s).summary_document()


def test_every_summary_key_a_run_writes_is_documented(document):
    names = _documented_names(DOC.read_text(encoding="utf-8"))
    keys = set(document)
    for key, value in document.items():
        if isinstance(value, dict) and key not in PER_SIGNAL | {"scenario"}:
            keys |= set(value)
    missing = sorted(keys - names)
    assert not missing, f"summary.json keys not in docs/results.md: {missing}"


def test_every_recorded_column_is_documented_with_its_unit():
    text = DOC.read_text(encoding="utf-8").split("## Recorded columns", 1)[1]
    rows = {m[0]: m[1] for m in re.findall(r"^\| `(\w+)` \| ([^|]+) \|", text, re.M)}
    assert set(rows) == set(SIGNALS)
    for name, sig in SIGNALS.items():
        assert rows[name].strip() == sig.unit, name


def test_readme_and_scenario_format_link_the_results_page():
    root = DOC.parents[1]
    assert "docs/results.md" in (root / "README.md").read_text(encoding="utf-8")
    assert "(results.md" in (root / "docs" / "scenario-format.md").read_text(encoding="utf-8")


def test_readme_and_docs_link_nothing_outside_the_repository():
    """Every Markdown link of README and docs/ resolves inside the repository, and none
    names ../shared (the design page is docs/design.md)."""
    root = DOC.parents[1]
    pages = [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    for page in pages:
        text = page.read_text(encoding="utf-8")
        assert "../shared" not in text and "/work/shared" not in text, page.name
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
            if "://" in target:
                continue
            resolved = (page.parent / target).resolve()
            assert resolved.is_relative_to(root), f"{page.name} links {target} outside"
            assert resolved.exists(), f"{page.name} links {target}, which does not exist"
    assert "docs/design.md" in (root / "README.md").read_text(encoding="utf-8")
