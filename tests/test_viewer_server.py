"""The viewer's local server serves its bundle and one scene, on 127.0.0.1 only, and
nothing else; ``palooza view`` prints its URL and stops cleanly on Ctrl-C."""

import http.client
import json
import re
import signal
import socket
import subprocess
import sys

import pytest
from viewer_support import grid_mesh, rolling_hills, viewing, write_shot

from palooza.apps.viewer.server import ViewerServer, bundle_files
from palooza.errors import PaloozaError

BUNDLE = {"/index.html": b"<!doctype html><title>t</title>", "/assets/app.js": b"console.log(1)"}
SCENE = {"scene.json": b'{"name": "s"}', "scene.bin": b"\x00" * 16}


@pytest.fixture
def server():
    with ViewerServer(dict(BUNDLE, **{"/": BUNDLE["/index.html"]}), SCENE) as s:
        yield s


def get(port, path, host=None, method="GET", address="127.0.0.1"):
    conn = http.client.HTTPConnection(address, port, timeout=10)
    headers = {"Host": host} if host else {}
    conn.request(method, path, headers=headers)
    response = conn.getresponse()
    body = response.read()
    conn.close()
    return response.status, body


def test_serves_the_page_bundle_and_scene_data(server):
    assert get(server.port, "/") == (200, BUNDLE["/index.html"])
    assert get(server.port, "/assets/app.js") == (200, BUNDLE["/assets/app.js"])
    status, body = get(server.port, "/scene/scene.json")
    assert status == 200 and json.loads(body) == {"name": "s"}
    assert get(server.port, "/scene/scene.bin?v=1") == (200, SCENE["scene.bin"])


@pytest.mark.parametrize("path", ["/assets/", "/scene/", "/assets", "/static/"])
def test_lists_no_directory(server, path):
    assert get(server.port, path)[0] == 404


@pytest.mark.parametrize(
    "path",
    [
        "/../pyproject.toml",
        "/scene/../../../etc/passwd",
        "/%2e%2e/%2e%2e/etc/passwd",
        "//etc/passwd",
        "/scene/%2e%2e%2fscene.json",
        "/assets/..%2f..%2fserver.py",
        "/etc/passwd",
    ],
)
def test_serves_no_path_outside_its_files(server, path):
    assert get(server.port, path)[0] == 404


def test_refuses_other_hosts_and_methods(server):
    assert get(server.port, "/", host="evil.example")[0] == 403
    assert get(server.port, "/", host=f"localhost:{server.port}")[0] == 200
    assert get(server.port, "/", method="POST")[0] == 501
    assert get(server.port, "/", method="DELETE")[0] == 501


@pytest.mark.parametrize("host", ["localhost:9000", "127.0.0.1:8765", "[::1]:9000", "localhost",
                                  "LOCALHOST:1234", "127.0.0.1"])
def test_accepts_loopback_hosts_on_any_port_as_through_an_ssh_tunnel(server, host):
    assert get(server.port, "/", host=host)[0] == 200


@pytest.mark.parametrize("host", ["evil.example:9000", "localhost.evil.example", "127.0.0.1.nip.io",
                                  "192.168.1.20:8000", "localhost:notaport", "[::1", ""])
def test_refuses_foreign_host_names_and_other_addresses(server, host):
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
    conn.putrequest("GET", "/", skip_host=True)
    if host:
        conn.putheader("Host", host)
    conn.endheaders()
    assert conn.getresponse().status == 403
    conn.close()


def test_a_chosen_address_is_accepted_as_its_own_host():
    with ViewerServer(BUNDLE, SCENE, host="127.0.0.2") as s:
        assert s.url == f"http://127.0.0.2:{s.port}/"
        assert get(s.port, "/index.html", host=f"127.0.0.2:{s.port}", address="127.0.0.2")[0] == 200
        assert get(s.port, "/index.html", host="other.example", address="127.0.0.2")[0] == 403


def test_view_warns_when_listening_beyond_loopback(tmp_path):
    from viewer_support import BUNDLE as BUILT

    if not BUILT.is_file():
        pytest.skip("the viewer bundle is not built")
    proc = subprocess.Popen([sys.executable, "-m", "palooza", "view", "--no-browser",
                             "--host", "0.0.0.0", "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = proc.stdout.readline()
        assert "http://127.0.0.1:" in url
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    assert "warning:" in err and "0.0.0.0" in err


def test_a_replaced_scene_is_served_in_place_of_the_old_one(server):
    from palooza.apps.viewer.watch import version_file

    server.replace_scene({"scene.json": b'{"name": "t"}', "version.json": version_file(4, True)})
    assert get(server.port, "/scene/scene.json") == (200, b'{"name": "t"}')
    assert get(server.port, "/scene/version.json") == (200, b'{"version": 4, "auto": true}')
    assert get(server.port, "/scene/scene.bin") == (200, SCENE["scene.bin"])


def _external_address():
    """A non-loopback address of this machine, or None."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("192.0.2.1", 9))  # TEST-NET-1: no packet is sent for UDP connect
            address = s.getsockname()[0]
        except OSError:
            return None
    return None if address.startswith("127.") else address


def test_listens_on_127_0_0_1_only(server):
    assert server._httpd.socket.getsockname()[0] == "127.0.0.1"
    address = _external_address()
    if address is None:
        pytest.skip("this machine has no non-loopback address to try")
    with pytest.raises(OSError):
        get(server.port, "/", address=address)


def test_view_prints_its_url_serves_the_shot_and_stops_on_ctrl_c(tmp_path):
    from viewer_support import BUNDLE as BUILT

    if not BUILT.exists():
        pytest.skip("the viewer bundle is not built: run `make viewer`")
    points, counts, indices = grid_mesh(6, height=rolling_hills)
    shot = write_shot(tmp_path / "s.usda", points, counts, indices)
    before = shot.read_bytes()
    with viewing(shot, timeout=20) as (proc, line):
        url = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        assert url, line
        port = int(url.group(1))
        status, body = get(port, "/")
        assert status == 200 and b"<canvas" in body
        status, body = get(port, "/scene/scene.json")
        assert status == 200 and json.loads(body)["ground"]["path"] == "/World/Ground"
    assert proc.returncode == 0, proc.output
    assert "stopped" in proc.output and "Traceback" not in proc.output
    assert shot.read_bytes() == before


def test_view_reports_a_missing_shot_in_one_line(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "palooza", "view", str(tmp_path / "no.usda"), "--no-browser"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    # One message (rich may wrap it at the console width), no traceback.
    message = " ".join(result.stderr.split())
    assert message.startswith("error:") and message.endswith("no such file"), result.stderr


def test_a_missing_bundle_tells_a_pip_user_to_reinstall_and_a_checkout_to_build_it(tmp_path):
    with pytest.raises(PaloozaError) as error:
        bundle_files(tmp_path)
    message = str(error.value)
    assert str(tmp_path / "index.html") in message
    assert "pip install --force-reinstall palooza" in message
    assert "`make viewer`" in message and "checkout" in message
