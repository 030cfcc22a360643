"""The viewer's local HTTP server: the built bundle and one shot's scene data, from
memory, on 127.0.0.1 only. Nothing else is reachable: no directory listing, no
file-system paths (requests are looked up in a fixed table), no other interfaces.
Each connection has an idle timeout and requests run on a fixed pool of worker
threads, so slow or abandoned clients cannot pile up; a connection that fails costs one
line on stderr.
"""

import mimetypes
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, HTTPServer
from pathlib import Path
from urllib.parse import urlsplit

from palooza.errors import PaloozaError

STATIC = Path(__file__).parent / "static"
HOST = "127.0.0.1"
TIMEOUT = 10.0  # seconds a connection may stay silent
WORKERS = 8  # requests served at once
BACKLOG = 64  # accepted connections waiting for a worker; more are closed at once


def bundle_files(static=STATIC):
    """``{url path: bytes}`` of the built bundle; the page is also served at ``/``."""
    index = static / "index.html"
    if not index.is_file():
        raise PaloozaError(
            f"the viewer bundle is not built ({index} is missing): run `make viewer`"
        )
    files = {
        "/" + p.relative_to(static).as_posix(): p.read_bytes()
        for p in sorted(static.rglob("*"))
        if p.is_file()
    }
    files["/"] = files["/index.html"]
    return files


def _handler(routes, allowed_hosts, connection_timeout):
    class Handler(BaseHTTPRequestHandler):
        server_version = "palooza-view"
        sys_version = ""
        # A request line too broken to name its version still gets a status line and
        # headers in the error reply, not a bare HTTP/0.9 body.
        default_request_version = "HTTP/1.0"
        # The socket's timeout: a request line, header or write that stalls this long
        # ends the connection (BaseHTTPRequestHandler closes it quietly).
        timeout = connection_timeout

        def _send(self, body):
            path = urlsplit(self.path).path
            if self.headers.get("Host") not in allowed_hosts():
                self.send_error(HTTPStatus.FORBIDDEN, "unexpected Host")
                return
            if path not in routes:
                self.send_error(HTTPStatus.NOT_FOUND)
                return
            data, kind = routes[path]
            self.send_response(HTTPStatus.OK)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(data)))
            self.send_header("Cache-Control", "no-store")
            self.send_header("X-Content-Type-Options", "nosniff")
            self.end_headers()
            if body:
                self.wfile.write(data)

        def do_GET(self):
            self._send(body=True)

        def do_HEAD(self):
            self._send(body=False)

        def log_message(self, format, *args):
            pass

    return Handler


class _PooledServer(HTTPServer):
    """An HTTPServer whose connections are served by ``workers`` threads, with at most
    ``backlog`` more waiting; beyond that a new connection is closed at once."""

    request_queue_size = 128  # the kernel's accept queue: accepted, then closed if full

    def __init__(self, address, handler, workers, backlog):
        self._pool = ThreadPoolExecutor(workers, thread_name_prefix="palooza-view")
        self._slots = threading.BoundedSemaphore(workers + backlog)
        super().__init__(address, handler)  # binds: closes the pool too if that fails

    def process_request(self, request, client_address):
        if not self._slots.acquire(blocking=False):
            self.shutdown_request(request)
            return
        self._pool.submit(self._serve, request, client_address)

    def _serve(self, request, client_address):
        try:
            self.finish_request(request, client_address)
        except Exception:
            self.handle_error(request, client_address)
        finally:
            self.shutdown_request(request)
            self._slots.release()

    def handle_error(self, request, client_address):
        """One line per failed connection (a client that hung up mid-response, say)."""
        exc = sys.exc_info()[1]
        host, port = client_address[:2]
        sys.stderr.write(f"palooza view: connection from {host}:{port} ended early "
                         f"({type(exc).__name__}: {exc})\n")

    def server_close(self):
        super().server_close()
        self._pool.shutdown(wait=False, cancel_futures=True)


def _content_type(path):
    if path == "/":
        return "text/html; charset=utf-8"
    kind = mimetypes.guess_type(path)[0] or "application/octet-stream"
    return (
        f"{kind}; charset=utf-8"
        if kind.startswith("text/") or kind.endswith(("javascript", "json"))
        else kind
    )


class ViewerServer:
    """Serve ``bundle`` ({path: bytes}) and ``scene`` files under ``/scene/`` on a free port.

    ``port=0`` picks a free port; ``url`` is the page. Use as a context manager, or call
    ``serve_forever()`` and ``close()``. Requests whose Host header is not this address
    are refused, so a web page cannot reach the server through DNS rebinding.
    timeout, workers, backlog: see :data:`TIMEOUT`, :data:`WORKERS`, :data:`BACKLOG`.
    """

    def __init__(self, bundle, scene, port=0, timeout=TIMEOUT, workers=WORKERS,
                 backlog=BACKLOG):
        files = dict(bundle)
        files.update({f"/scene/{name}": data for name, data in scene.items()})
        routes = {path: (data, _content_type(path)) for path, data in files.items()}
        try:
            self._httpd = _PooledServer((HOST, port), _handler(routes, self._hosts, timeout),
                                        workers, backlog)
        except OSError as exc:
            raise PaloozaError(f"cannot serve on {HOST}:{port}: {exc.strerror or exc}") from None
        self.port = self._httpd.server_address[1]
        self.url = f"http://{HOST}:{self.port}/"
        self._thread = None

    def _hosts(self):
        return {f"{HOST}:{self.port}", f"localhost:{self.port}"}

    def serve_forever(self):
        self._httpd.serve_forever(poll_interval=0.2)

    def start(self):
        """Serve from a background thread (tests, scripts)."""
        self._thread = threading.Thread(target=self.serve_forever, daemon=True)
        self._thread.start()
        return self

    def close(self):
        if self._thread is not None:
            self._httpd.shutdown()
            self._thread.join()
        self._httpd.server_close()

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()
