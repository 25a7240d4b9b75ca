"""Quick to start, quick to stop (issue 8): `--help` and `scenarios` import no heavy module;
Ctrl-C is one line and exit code 130, at start-up and during a run, and writes nothing."""

from __future__ import annotations

import signal
import subprocess
import sys

import numpy as np
import pytest

from contactroll.interrupt import EXIT_INTERRUPTED, MESSAGE

HEAVY = {"numpy", "scipy", "matplotlib", "pandas", "pyarrow", "pint", "pydantic", "rich"}
IMPORT_LINE = "import time:"


def _imported(stderr: str) -> set[str]:
    """Top-level packages named in a ``python -X importtime`` log."""
    names = set()
    for line in stderr.splitlines():
        if line.startswith(IMPORT_LINE) and "|" in line:
            names.add(line.rsplit("|", 1)[1].strip().split(".")[0])
    return names


# Recent typer (0.2x) coerces every invoked command's parameters with pydantic TypeAdapters,
# so a command that runs imports pydantic whatever contactroll does; `--help` does not.
@pytest.mark.parametrize(
    "args, allowed",
    [(["--help"], set()), (["scenarios"], {"pydantic"}), (["simulate", "--help"], {"pydantic"})],
)
def test_help_and_scenarios_import_no_heavy_module(args, allowed):
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "contactroll", *args],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    imported = _imported(proc.stderr)
    assert "typer" in imported  # the log is read right
    assert not imported & (HEAVY - allowed), sorted(imported & HEAVY)


def test_simulate_with_its_report_imports_neither_scipy_nor_pandas(tmp_path):
    """`make run`: the summary's damping-loop margins are numpy (scipy.linalg and
    scipy.optimize cost 0.3 s to import), the parquet writer does not let pyarrow probe for
    pandas (0.2 s)."""
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "contactroll", "simulate", "paper-winder"]
        + ["--out", str(tmp_path / "run"), "-q"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    imported = _imported(proc.stderr)
    assert {"matplotlib", "pyarrow"} <= imported  # the report and the files were written
    assert not imported & {"scipy", "pandas", "pint"}, sorted(imported & {"scipy", "pandas"})


def test_report_of_a_result_imports_neither_scipy_nor_pandas(tmp_path):
    """`contactroll report DIR` reads the columns from their Arrow buffers (pyarrow's
    to_numpy imports pandas, 0.2 s)."""
    from contactroll.result import Result

    t = np.linspace(0.0, 1.0, 2001)
    cols = {"t": t, "x_cw": 1e-4 * np.sin(20 * np.pi * t), "delta": 1e-5 + 0 * t}
    Result(cols, [], {}, {"name": "fake"}, {"bouncing": False}).save(tmp_path / "run")
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "contactroll", "report", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    imported = _imported(proc.stderr)
    assert {"matplotlib", "pyarrow"} <= imported
    assert not imported & {"scipy", "pandas", "pint"}, sorted(imported & {"scipy", "pandas"})
    back = Result.load(tmp_path / "run")
    np.testing.assert_array_equal(back.columns["x_cw"], cols["x_cw"])
    back.columns["x_cw"] *= 2.0  # a loaded column is an ordinary, writable array


def _interrupt_after_import(module: str, out, tmp_path) -> subprocess.CompletedProcess:
    """Start ``contactroll simulate paper-winder-full --out OUT`` and send SIGINT as soon as
    ``module`` has been imported (read from the importtime log on stderr)."""
    proc = subprocess.Popen(
        [sys.executable, "-X", "importtime", "-m", "contactroll", "simulate"]
        + ["paper-winder-full", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if line.startswith(IMPORT_LINE) and line.rsplit("|", 1)[-1].strip() == module:
            proc.send_signal(signal.SIGINT)
            break
    stdout, rest = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, "".join(seen) + rest)


def _said(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln and not ln.startswith(IMPORT_LINE)]


@pytest.mark.parametrize(
    "module",
    [
        "typer",  # while the command line's modules are being imported
        "contactroll._core",  # the native core is loaded: the run is under way in Rust
    ],
)
def test_ctrl_c_is_one_line_exit_130_and_writes_nothing(module, tmp_path):
    out = tmp_path / "result"
    proc = _interrupt_after_import(module, out, tmp_path)
    assert proc.returncode == EXIT_INTERRUPTED, proc.stderr[-3000:]
    assert _said(proc.stderr) == [MESSAGE]
    assert proc.stdout == ""
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == []
