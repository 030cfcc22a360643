"""The viewer's server under bad clients: ones that hang up mid-response cost one line
each, silent ones are dropped after the idle timeout, and no number of them can take
more than the worker pool's threads or stop the server for longer than the timeout."""

import http.client
import socket
import struct
import threading
import time

from palooza.apps.viewer.server import ViewerServer

BIG = b"x" * (32 << 20)


def _get(port, path="/", timeout=10):
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    conn.request("GET", path, headers={"Host": f"127.0.0.1:{port}"})
    response = conn.getresponse()
    return response.status, response.read()


def _hang_up_mid_response(port):
    """Ask for the big file, read a little, then reset the connection."""
    s = socket.create_connection(("127.0.0.1", port))
    s.sendall(f"GET /big HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode())
    s.recv(1024)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    s.close()


def test_clients_that_hang_up_mid_response_cost_one_line_each(capsys):
    err = ""
    with ViewerServer({"/": b"page", "/big": BIG}, {}, workers=4) as server:
        for _ in range(20):
            _hang_up_mid_response(server.port)
        deadline = time.monotonic() + 20
        while err.count("\n") < 20 and time.monotonic() < deadline:
            time.sleep(0.05)
            err += capsys.readouterr().err
        assert _get(server.port) == (200, b"page")
    err += capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 20, err
    assert all(line.startswith("palooza view: connection from 127.0.0.1:") for line in lines)
    assert "Traceback" not in err


def test_silent_connections_take_no_more_threads_than_the_pool():
    with ViewerServer({"/": b"page"}, {}, timeout=0.5, workers=4, backlog=8) as server:
        before = threading.active_count()
        idle = []
        for _ in range(100):
            s = socket.create_connection(("127.0.0.1", server.port))
            s.sendall(b"GET / HTTP/1.1\r\nHost: ")  # half a request, then silence
            idle.append(s)
        time.sleep(0.3)
        assert threading.active_count() <= before + 4
        # The queue's 12 silent clients time out 4 at a time; then pages are served again.
        time.sleep(3 * 0.5 + 0.5)
        assert _get(server.port) == (200, b"page")
        for s in idle:
            s.close()


def test_each_silent_connection_is_closed_by_the_server():
    with ViewerServer({"/": b"page"}, {}, timeout=0.3, workers=2, backlog=2) as server:
        idle = [socket.create_connection(("127.0.0.1", server.port)) for _ in range(10)]
        for s in idle:
            s.settimeout(10)
            start = time.monotonic()
            while s.recv(1024):  # whatever the server sends, it then closes
                pass
            assert time.monotonic() - start < 10
            s.close()
