"""The viewer's processes: the meshcat server dies with its parent, whatever kills the parent; it
answers loopback names only; a server that fails or hangs at start-up is a ViewerError in bounded
time."""

from __future__ import annotations

import http.client
import signal
import subprocess
import sys
import time
from urllib.parse import urlsplit

import psutil
import pytest

from pingrasp.viz._meshcat_server import is_loopback_host
from pingrasp.viz.viewer import LocalMeshcatServer, ViewerError

from ..test_cli import BASE, listening, read_line


def start_view(tmp_path) -> tuple[subprocess.Popen, list[psutil.Process]]:
    process = subprocess.Popen(
        [*BASE, "view", "--object", "sphere", "--seconds", "120"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        cwd=tmp_path,
    )
    line = read_line(process)
    assert "meshcat viewer at http://127.0.0.1:" in line, line
    servers = psutil.Process(process.pid).children(recursive=True)
    assert servers, "the meshcat server runs as a child process"
    return process, servers


def gone(servers: list[psutil.Process], timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if all(not s.is_running() or s.status() == psutil.STATUS_ZOMBIE for s in servers):
            return True
        time.sleep(0.1)
    return False


@pytest.mark.subprocess
@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM, signal.SIGHUP])
def test_the_server_dies_with_its_parent(tmp_path, signum):
    process, servers = start_view(tmp_path)
    try:
        process.send_signal(signum)
        process.wait(timeout=20)
        assert gone(servers, timeout=10), [s.pid for s in servers if s.is_running()]
        ports = [
            c for c in psutil.net_connections(kind="inet") if c.pid in {s.pid for s in servers}
        ]
        assert not [c for c in ports if c.status == psutil.CONN_LISTEN]
    finally:
        for server in servers:
            if server.is_running():
                server.kill()
        process.stdout.close()


def request(url: str, host: str, headers: dict[str, str] | None = None) -> int:
    parts = urlsplit(url)
    connection = http.client.HTTPConnection(parts.hostname, parts.port, timeout=10)
    connection.putrequest("GET", "/" if headers else parts.path, skip_host=True)
    connection.putheader("Host", host)
    for key, value in (headers or {}).items():
        connection.putheader(key, value)
    connection.endheaders()
    status = connection.getresponse().status
    connection.close()
    return status


def test_only_loopback_names_are_served():
    websocket = {
        "Upgrade": "websocket",
        "Connection": "Upgrade",
        "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==",
        "Sec-WebSocket-Version": "13",
    }
    with LocalMeshcatServer() as server:
        port = urlsplit(server.web_url).port
        assert request(server.web_url, f"127.0.0.1:{port}") == 200
        assert request(server.web_url, f"localhost:{port}") == 200
        # DNS rebinding: a page of attacker.example resolving to 127.0.0.1.
        assert request(server.web_url, f"attacker.example:{port}") == 403
        loopback = {**websocket, "Origin": f"http://127.0.0.1:{port}"}
        assert request(server.web_url, f"127.0.0.1:{port}", loopback) == 101
        foreign = {**websocket, "Origin": "http://attacker.example"}
        assert request(server.web_url, f"127.0.0.1:{port}", foreign) == 403
        assert request(server.web_url, f"attacker.example:{port}", loopback) == 403
        sockets = listening(psutil.Process(server.process.pid))
        assert sockets and all(s.laddr.ip == "127.0.0.1" for s in sockets)


@pytest.mark.parametrize(
    ("value", "loopback"),
    [
        ("127.0.0.1:7000", True),
        ("localhost", True),
        ("[::1]:7000", True),
        ("http://[::1]:70", True),
        ("LOCALHOST:1", True),
        ("127.0.0.1.attacker.example", False),
        ("localhost.attacker", False),
        ("", False),
        (None, False),
        ("http://10.0.0.1", False),
        ("[::1", False),
    ],
)
def test_loopback_names(value, loopback):
    assert is_loopback_host(value) is loopback


@pytest.mark.subprocess
def test_a_server_that_fails_is_a_viewer_error(monkeypatch):
    monkeypatch.setattr(
        LocalMeshcatServer,
        "command",
        (sys.executable, "-c", "import sys; sys.exit('no bridge here')"),
    )
    with pytest.raises(ViewerError, match="no bridge here"):
        LocalMeshcatServer(timeout=20)


@pytest.mark.subprocess
def test_a_server_that_hangs_is_a_viewer_error_in_time(monkeypatch):
    monkeypatch.setattr(
        LocalMeshcatServer, "command", (sys.executable, "-c", "import time; time.sleep(60)")
    )
    start = time.monotonic()
    with pytest.raises(ViewerError, match="no address within 1 s"):
        LocalMeshcatServer(timeout=1.0)
    assert time.monotonic() - start < 15  # the deadline holds; not a timing assertion on speed
