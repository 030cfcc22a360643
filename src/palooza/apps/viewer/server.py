"""The viewer's local HTTP server: the built bundle and one shot's scene data, from
memory, on 127.0.0.1 unless told otherwise. Nothing else is reachable: no directory
listing, no file-system paths (requests are looked up in a fixed table). Each
connection has an idle timeout and requests run on a fixed pool of worker threads, so
slow or abandoned clients cannot pile up; a connection that fails costs one line on
stderr.
"""

from __future__ import annotations

import ipaddress
import mimetypes
import socket
import sys
import threading
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, HTTPServer
from pathlib import Path
from types import TracebackType
from typing import Any, Self
from urllib.parse import urlsplit

from palooza.errors import PaloozaError

STATIC = Path(__file__).parent / "static"
HOST = "127.0.0.1"
TIMEOUT = 10.0  # seconds a connection may stay silent
WORKERS = 8  # requests served at once
BACKLOG = 64  # accepted connections waiting for a worker; more are closed at once
LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})


def bundle_files(static: Path = STATIC) -> dict[str, bytes]:
    """``{url path: bytes}`` of the built bundle; the page is also served at ``/``."""
    index = static / "index.html"
    if not index.is_file():
        raise PaloozaError(
            f"this palooza installation has no built viewer ({index} is missing): "
            "reinstall palooza from its wheel or sdist (pip install --force-reinstall "
            "palooza), which include the viewer; in a source checkout, `make viewer` builds it"
        )
    files = {
        "/" + p.relative_to(static).as_posix(): p.read_bytes()
        for p in sorted(static.rglob("*"))
        if p.is_file()
    }
    files["/"] = files["/index.html"]
    return files


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) is this machine only."""
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def host_allowed(header: str | None, bound: str) -> bool:
    """Whether a request's ``Host`` header names this server, on any port.

    ``localhost``, ``127.0.0.1`` and ``[::1]`` are always accepted (an SSH tunnel from
    another local port keeps its own port in the header), and so is the address the
    server is bound to (any IP address when bound to all of them). Other host names are
    refused: a page from elsewhere that rebinds its name to this address is not served.
    """
    try:
        split = urlsplit("//" + (header or ""))
        name, _ = split.hostname, split.port  # .port raises on a malformed port
    except ValueError:
        return False
    if not name:
        return False
    if name in LOOPBACK_NAMES or name == bound:
        return True
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return bound in ("0.0.0.0", "::", "")


def _handler(routes: Mapping[str, tuple[bytes, str]], allowed_host: Callable[[str | None], bool],
             connection_timeout: float) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        server_version = "palooza-view"
        sys_version = ""
        # A request line too broken to name its version still gets a status line and
        # headers in the error reply, not a bare HTTP/0.9 body.
        default_request_version = "HTTP/1.0"
        # The socket's timeout: a request line, header or write that stalls this long
        # ends the connection (BaseHTTPRequestHandler closes it quietly).
        timeout = connection_timeout

        def send_response_only(self, code: int, message: str | None = None) -> None:
            """The base class's status line, for HTTP/0.x requests too: it leaves the
            status line and headers out of a reply to one, so an error the parse found
            after reading such a version (the fuzzer's "GET / HET / HTTP/0.9") or a 403
            went out as a bare body."""
            if self.request_version.startswith("HTTP/0."):
                self.request_version = "HTTP/1.0"
                self.close_connection = True
            super().send_response_only(code, message)

        def _send(self, body: bool) -> None:
            path = urlsplit(self.path).path
            if not allowed_host(self.headers.get("Host")):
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

        def do_GET(self) -> None:
            self._send(body=True)

        def do_HEAD(self) -> None:
            self._send(body=False)

        def log_message(self, format: str, *args: Any) -> None:
            pass

    return Handler


def _content_type(path: str) -> str:
    if path == "/":
        return "text/html; charset=utf-8"
    kind = mimetypes.guess_type(path)[0] or "application/octet-stream"
    return (
        f"{kind}; charset=utf-8"
        if kind.startswith("text/") or kind.endswith(("javascript", "json"))
        else kind
    )


class _PooledServer(HTTPServer):
    """An HTTPServer whose connections are served by ``workers`` threads, with at most
    ``backlog`` more waiting; beyond that a new connection is closed at once."""

    request_queue_size = 128  # the kernel's accept queue: accepted, then closed if full

    def __init__(self, address: tuple[str, int], handler: type[BaseHTTPRequestHandler],
                 workers: int, backlog: int) -> None:
        self._pool = ThreadPoolExecutor(workers, thread_name_prefix="palooza-view")
        self._slots = threading.BoundedSemaphore(workers + backlog)
        super().__init__(address, handler)  # binds: closes the pool too if that fails

    def process_request(self, request: Any, client_address: Any) -> None:
        if not self._slots.acquire(blocking=False):
            self.shutdown_request(request)
            return
        self._pool.submit(self._serve, request, client_address)

    def _serve(self, request: Any, client_address: Any) -> None:
        try:
            self.finish_request(request, client_address)
        except Exception:
            self.handle_error(request, client_address)
        finally:
            self.shutdown_request(request)
            self._slots.release()

    def handle_error(self, request: Any, client_address: Any) -> None:
        """One line per failed connection (a client that hung up mid-response, say)."""
        exc = sys.exc_info()[1]
        host, port = client_address[:2]
        sys.stderr.write(f"palooza view: connection from {host}:{port} ended early "
                         f"({type(exc).__name__}: {exc})\n")

    def server_close(self) -> None:
        super().server_close()
        self._pool.shutdown(wait=False, cancel_futures=True)


class ViewerServer:
    """Serve ``bundle`` ({path: bytes}) and ``scene`` files under ``/scene/`` on a free port.

    ``port=0`` picks a free port; ``host`` is the address to listen on (loopback by
    default); ``url`` is the page. Use as a context manager, or call ``serve_forever()``
    and ``close()``. Requests whose Host header is not a loopback name or this address
    are refused (see :func:`host_allowed`), so a web page cannot reach the server
    through DNS rebinding. timeout, workers, backlog: see :data:`TIMEOUT`,
    :data:`WORKERS`, :data:`BACKLOG`.
    """

    def __init__(self, bundle: Mapping[str, bytes], scene: Mapping[str, bytes], port: int = 0,
                 host: str = HOST, timeout: float = TIMEOUT, workers: int = WORKERS,
                 backlog: int = BACKLOG) -> None:
        files = dict(bundle)
        files.update({f"/scene/{name}": data for name, data in scene.items()})
        routes = {path: (data, _content_type(path)) for path, data in files.items()}
        server: type[_PooledServer] = _PooledServer
        if ":" in host:
            server = type("PooledServer6", (_PooledServer,), {"address_family": socket.AF_INET6})
        self.host = host
        self._routes = routes
        try:
            self._httpd = server((host, port), _handler(routes, self._allowed, timeout),
                                 workers, backlog)
        except OSError as exc:
            raise PaloozaError(f"cannot serve on {host}:{port}: {exc.strerror or exc}") from None
        self.port = self._httpd.server_address[1]
        shown = "127.0.0.1" if host in ("0.0.0.0", "") else "::1" if host == "::" else host
        self.url = f"http://{f'[{shown}]' if ':' in shown else shown}:{self.port}/"
        self._thread: threading.Thread | None = None

    def _allowed(self, header: str | None) -> bool:
        return host_allowed(header, self.host)

    def replace_scene(self, scene: Mapping[str, bytes]) -> None:
        """Serve ``scene`` ({name: bytes}) under ``/scene/`` from now on (a reloaded shot)."""
        self._routes.update({f"/scene/{name}": (data, _content_type(f"/scene/{name}"))
                             for name, data in scene.items()})

    def serve_forever(self) -> None:
        self._httpd.serve_forever(poll_interval=0.2)

    def start(self) -> Self:
        """Serve from a background thread (tests, scripts)."""
        self._thread = threading.Thread(target=self.serve_forever, daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        if self._thread is not None:
            self._httpd.shutdown()
            self._thread.join()
        self._httpd.server_close()

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, *exc: type[BaseException] | BaseException | TracebackType | None) -> None:
        self.close()
