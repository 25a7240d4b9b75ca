"""``contactroll twin [SCENARIO] [--config FILE]``, ``contactroll twin trust CERT`` and
``contactroll twin hash``: the real-time twin with its OPC UA server and web HMI
(:mod:`contactroll.twin`). Errors as in :mod:`contactroll.cli`: one line, exit code 2."""

from __future__ import annotations

import asyncio
import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from .cli_common import EXIT_FAILED, fail

__all__ = ["twin_command"]

Args = Annotated[
    list[str] | None,
    typer.Argument(
        help="SCENARIO (file or shipped name, default paper-winder); or `trust CERT` to trust"
        " a client certificate (PEM or DER); or `hash` to hash a password read from stdin.",
        show_default=False,
    ),
]
ConfigOpt = Annotated[
    Path | None, typer.Option("--config", "-c", help="Twin config (TOML): ports, users, limits.")
]
Duration = Annotated[
    float | None, typer.Option(help="Stop after this many seconds and print the pacing stats.")
]


def _config(path: Path | None):
    from .twin.config import TwinConfigError, load_twin_config

    try:
        return load_twin_config(path)
    except TwinConfigError as exc:
        fail(str(exc))


def _trust(cert: str, config_path: Path | None) -> None:
    from .twin.security import TrustList

    config = _config(config_path)
    try:
        data = Path(cert).read_bytes()
    except OSError as exc:
        fail(f"CERT: cannot read {cert}: {exc.strerror or exc}")
    try:
        path = TrustList(config.state_dir).trust(data)
    except ValueError as exc:
        fail(f"CERT: {cert} is {exc}")
    typer.echo(f"trusted: {path}")


def _hash() -> None:
    from .twin.users import hash_password

    password = sys.stdin.readline().rstrip("\n")
    if not password:
        fail("hash: give the password on stdin (one line, not empty)")
    typer.echo(hash_password(password))


def twin_command(args: Args = None, config: ConfigOpt = None, duration: Duration = None) -> None:
    """Run the real-time twin: the core paced to the wall clock, an OPC UA server
    (SignAndEncrypt only, users and roles from --config) and the web HMI."""
    args = list(args or [])
    if args and args[0] == "trust":
        if len(args) != 2:
            fail("twin trust: give one CERT file")
        return _trust(args[1], config)
    if args and args[0] == "hash":
        if len(args) != 1:
            fail("twin hash: takes no argument (the password comes on stdin)")
        return _hash()
    if len(args) > 1:
        fail(f"twin: one SCENARIO at most, got {' '.join(args)}")
    if duration is not None and not duration > 0:
        fail(f"--duration: {duration} is outside the allowed range (0, inf)")
    from .cli import resolve_scenario
    from .scenario import ScenarioError, load_scenario

    twin_config = _config(config)
    path = resolve_scenario(args[0] if args else "paper-winder")
    try:
        scenario = load_scenario(path)
    except ScenarioError as exc:
        fail(str(exc))
    from .twin.run import TwinStartError, serve

    until = None
    if duration is not None:

        async def until() -> None:
            await asyncio.sleep(duration)

    try:
        stats = asyncio.run(serve(scenario.to_core_config(), twin_config, typer.echo, until))
    except TwinStartError as exc:
        fail(str(exc))
    except ValueError as exc:  # the core refused the scenario
        fail(str(exc))
    typer.echo("pacing  " + json.dumps(stats))
    if stats.get("error"):
        typer.echo(f"error: the core stopped: {stats['error']}", err=True)
        raise typer.Exit(EXIT_FAILED)
