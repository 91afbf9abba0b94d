"""The Foxglove port pre-check (`check_port`) binds as the server does: a connection of an
earlier session left in TIME-WAIT does not make the port look in use, a listener does."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from idiotypic_robot.bag.foxglove_server import check_port
from idiotypic_robot.errors import InputError

HOST = "127.0.0.1"
TIME_WAIT = "06"  # the st column of /proc/net/tcp


def _listener(reuse: bool) -> socket.socket:
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if reuse:  # as the SDK's (tokio) listener binds
        server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind((HOST, 0))
    server.listen(1)
    return server


def _in_time_wait(port: int) -> bool | None:
    """Whether a socket of local `port` is in TIME-WAIT (None: /proc/net/tcp not readable)."""
    try:
        rows = Path("/proc/net/tcp").read_text().splitlines()[1:]
    except OSError:
        return None
    local = f":{port:04X}"
    return any(r.split()[1].endswith(local) and r.split()[3] == TIME_WAIT for r in rows)


def _session_ended_by_server() -> int:
    """A port whose listener is closed after the server side closed a client's connection
    first (as the Foxglove server does when a session ends): only TIME-WAIT remains."""
    server = _listener(reuse=True)
    port = server.getsockname()[1]
    client = socket.create_connection((HOST, port), timeout=5)
    connection, _ = server.accept()
    connection.close()  # the server's FIN first: its side goes FIN-WAIT, then TIME-WAIT
    while client.recv(4096):
        pass
    client.close()
    server.close()
    return port


def test_a_time_wait_socket_is_not_a_port_in_use() -> None:
    port = _session_ended_by_server()
    assert _in_time_wait(port) in (True, None)
    check_port(HOST, port)  # no error: the server could bind it now
    with socket.socket() as again:  # what the server does with it
        again.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        again.bind((HOST, port))


@pytest.mark.parametrize("reuse", [True, False])
def test_a_listening_socket_is_a_port_in_use(reuse: bool) -> None:
    with _listener(reuse) as server:
        port = server.getsockname()[1]
        with pytest.raises(InputError, match=f"Foxglove port {port} on {HOST} is already in "
                                             r"use \(choose another with --foxglove PORT\)"):
            check_port(HOST, port)
