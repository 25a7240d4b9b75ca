"""``contactroll twin``: bad input is one line and exit code 2; trust, hash; a short run."""

from __future__ import annotations

import json
import socket

import pytest

pytest.importorskip("asyncua")

from twin_support import client_certificate, free_port  # noqa: E402

from contactroll.cli import main  # noqa: E402
from contactroll.twin.security import TrustList  # noqa: E402
from contactroll.twin.users import hash_password, verify_password  # noqa: E402


def _error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: ")
    return err[0]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("[opcua\nport = 1", "not valid TOML"),
        ("[opcua]\nport = 70000", "opcua.port: 70000"),
        ("[opcua]\nanonymous = 'yes'", "opcua.anonymous"),
        ("[users.bob]\nrole = 'operator'", "users.bob.password_hash: missing"),
        ("[users.bob]\nrole = 'operator'\npassword_hash = 'secret'", "users.bob.password_hash"),
        ("[users.bob]\nrole = 'admin'\npassword_hash = 'x'", "users.bob.role"),
        ("[hmi]\nprt = 8080", "hmi.prt: unknown key"),
    ],
)
def test_a_bad_config_is_a_one_line_error_naming_the_field(tmp_path, capsys, text, expected):
    path = tmp_path / "twin.toml"
    path.write_text(text)
    assert main(["twin", "--config", str(path)]) == 2
    assert expected in _error_line(capsys)


def _config(tmp_path, opcua_port: int, hmi_port: int = 0):
    path = tmp_path / "twin.toml"
    path.write_text(
        f"[opcua]\nport = {opcua_port}\n[hmi]\nport = {hmi_port}\n"
        f"[twin]\nstate_dir = 'state'\n"
        f"[users.alice]\nrole = 'operator'\npassword_hash = '{hash_password('pw')}'\n"
    )
    return path


def test_a_port_in_use_is_a_one_line_error(tmp_path, capsys, small_toml):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        code = main(["twin", str(small_toml), "--config", str(_config(tmp_path, port))])
    assert code == 2
    assert f"opcua.port: port {port} on 127.0.0.1 is in use" in _error_line(capsys)


def test_trust_puts_a_certificate_into_the_trust_list_and_refuses_a_non_certificate(
    tmp_path, capsys
):
    cert, key = client_certificate(tmp_path / "c")
    config = _config(tmp_path, free_port())
    assert main(["twin", "trust", str(cert), "--config", str(config)]) == 0
    assert TrustList(tmp_path / "state").is_trusted(cert.read_bytes())
    capsys.readouterr()
    assert main(["twin", "trust", str(key), "--config", str(config)]) == 2
    assert "not a PEM or DER X.509 certificate" in _error_line(capsys)


def test_hash_makes_a_hash_that_verifies(monkeypatch, capsys):
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO("s3cret\n"))
    assert main(["twin", "hash"]) == 0
    stored = capsys.readouterr().out.strip()
    assert verify_password("s3cret", stored) and not verify_password("other", stored)


def test_a_short_run_serves_and_reports_its_pacing(tmp_path, capsys, small_toml):
    config = _config(tmp_path, free_port())
    assert main(["twin", str(small_toml), "--config", str(config), "--duration", "1"]) == 0
    out = capsys.readouterr().out
    assert "opc.tcp://127.0.0.1:" in out
    stats = json.loads(out.split("pacing  ", 1)[1].splitlines()[0])
    # 1 s of wall time in batches of 2 ms: about 500 batches stepped.
    assert stats["batches"] > 250 and stats["samples_per_batch"] == 16
    assert stats["error"] is None
    assert (tmp_path / "state/pki/own/cert.der").is_file()
