"""The viewer's local HTTP server: the built bundle and one shot's scene data, from
memory, on 127.0.0.1 unless told otherwise. Nothing else is reachable: no directory
listing, no file-system paths (requests are looked up in a fixed table).
"""

import ipaddress
import mimetypes
import socket
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import urlsplit

from palooza.errors import PaloozaError

STATIC = Path(__file__).parent / "static"
HOST = "127.0.0.1"
LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})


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


def is_loopback(host):
    """Whether ``host`` (a name or an address) is this machine only."""
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def host_allowed(header, bound):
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


def _handler(routes, allowed_host):
    class Handler(BaseHTTPRequestHandler):
        server_version = "palooza-view"
        sys_version = ""

        def _send(self, body):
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

        def do_GET(self):
            self._send(body=True)

        def do_HEAD(self):
            self._send(body=False)

        def log_message(self, format, *args):
            pass

    return Handler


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

    ``port=0`` picks a free port; ``host`` is the address to listen on (loopback by
    default); ``url`` is the page. Use as a context manager, or call ``serve_forever()``
    and ``close()``. Requests whose Host header is not a loopback name or this address
    are refused (see :func:`host_allowed`), so a web page cannot reach the server
    through DNS rebinding.
    """

    def __init__(self, bundle, scene, port=0, host=HOST):
        files = dict(bundle)
        files.update({f"/scene/{name}": data for name, data in scene.items()})
        routes = {path: (data, _content_type(path)) for path, data in files.items()}
        server = ThreadingHTTPServer
        if ":" in host:
            server = type("ThreadingHTTPServer6", (ThreadingHTTPServer,),
                          {"address_family": socket.AF_INET6})
        self.host = host
        self._routes = routes
        self._httpd = server((host, port), _handler(routes, self._allowed))
        self._httpd.daemon_threads = True
        self.port = self._httpd.server_address[1]
        shown = "127.0.0.1" if host in ("0.0.0.0", "") else "::1" if host == "::" else host
        self.url = f"http://{f'[{shown}]' if ':' in shown else shown}:{self.port}/"
        self._thread = None

    def _allowed(self, header):
        return host_allowed(header, self.host)

    def replace_scene(self, scene):
        """Serve ``scene`` ({name: bytes}) under ``/scene/`` from now on (a reloaded shot)."""
        self._routes.update({f"/scene/{name}": (data, _content_type(f"/scene/{name}"))
                             for name, data in scene.items()})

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
