"""``sharedtable study serve``: bad databases and ports are one error line, before serving."""

from __future__ import annotations

import socket

import pytest

from sharedtable.cli import run


def _error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("error: ") and len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    return err


def test_bad_databases_and_ports(tmp_path, capsys):
    cases = [
        (["--db", str(tmp_path / "no" / "x.db")], "does not exist"),
        (["--db", "postgresql://u:p@127.0.0.1:1/none"], "cannot open postgresql://"),
        (["--db", "oracle://x/y"], "unsupported database 'oracle'"),
        (["--port", "0"], "--port must be in 1..65535, got 0"),
        (["--max-play", "0"], "--max-play must be at least 1, got 0"),
    ]
    for argv, fragment in cases:
        assert run(["study", "serve", *argv]) == 2, argv
        assert fragment in _error(capsys)


def test_a_port_in_use_is_refused(tmp_path, capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        db = f"sqlite:///{tmp_path / 's.db'}"
        assert run(["study", "serve", "--db", db, "--port", str(port)]) == 2
        assert f"cannot listen on 127.0.0.1:{port}" in _error(capsys)


@pytest.mark.parametrize("command", ["serve", "export", "upgrade"])
def test_help_names_the_database_option(command, capsys):
    assert run(["study", command, "--help"]) == 0
    assert "--db" in capsys.readouterr().out
