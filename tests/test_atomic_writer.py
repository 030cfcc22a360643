"""The atomic writer under faults: killed at every stage of a write, the destination is
the old file or the complete new one, and no temporary is left but after SIGKILL; new
files get 0666 less the umask and a replaced file keeps its mode."""

import os
import signal
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from palooza.errors import PaloozaError
from palooza.io.atomic import atomic_path

STAGES = ("before-write", "mid-write", "before-rename", "after-rename")
OLD = b"old file\n"
NEW = b"new-" * 100_000 + b"end\n"  # the writer builds the same bytes

WRITER = textwrap.dedent("""
    import sys, time
    from palooza.io import atomic

    target, stop = sys.argv[1], sys.argv[2]
    NEW = b"new-" * 100_000 + b"end\\n"

    def stage(name):
        if name == stop:
            print(name, flush=True)
            # A handled signal ends the wait by raising; one held back after the rename
            # does not, so that wait is short.
            time.sleep(2 if name == "after-rename" else 60)

    with atomic.handle_signals():
        try:
            stage("before-write")
            with atomic.atomic_path(target) as tmp:
                with open(tmp, "wb") as f:
                    f.write(NEW[: len(NEW) // 2])
                    f.flush()
                    stage("mid-write")
                    f.write(NEW[len(NEW) // 2:])
                stage("before-rename")
            stage("after-rename")
        except atomic.Interrupted as exc:
            sys.exit(exc.exit_status)
""")


def _write_and_kill(tmp_path, stop, signum):
    target = tmp_path / "out.bin"
    target.write_bytes(OLD)
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(target), stop],
                            stdout=subprocess.PIPE, env={**os.environ,
                            "PYTHONPATH": str(Path(__file__).parents[1] / "src")})
    assert proc.stdout.readline().decode().strip() == stop
    proc.send_signal(signum)
    proc.wait(timeout=30)
    return target, proc.returncode


@pytest.mark.parametrize("stop", STAGES)
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP,
                                    signal.SIGKILL])
def test_a_killed_write_leaves_the_old_file_or_the_whole_new_one(tmp_path, stop, signum):
    target, status = _write_and_kill(tmp_path, stop, signum)
    renamed = stop == "after-rename"
    assert target.read_bytes() == (NEW if renamed else OLD)
    left = [p.name for p in tmp_path.iterdir() if p != target]
    if signum == signal.SIGKILL:
        assert status == -signal.SIGKILL
        assert not left or stop in ("mid-write", "before-rename")
    else:
        assert status == (0 if renamed else 128 + signum)
        assert left == []


def test_new_files_get_the_umask_mode_and_replaced_files_keep_theirs(tmp_path):
    old = os.umask(0o027)
    try:
        with atomic_path(tmp_path / "new.txt") as tmp:
            tmp.write_text("x")
        assert stat.S_IMODE((tmp_path / "new.txt").stat().st_mode) == 0o640
        kept = tmp_path / "kept.txt"
        kept.write_text("old")
        kept.chmod(0o604)
        with atomic_path(kept) as tmp:
            tmp.write_text("new")
        assert stat.S_IMODE(kept.stat().st_mode) == 0o604 and kept.read_text() == "new"
    finally:
        os.umask(old)


def test_an_output_that_is_an_input_is_refused_through_links(tmp_path):
    source = tmp_path / "in.txt"
    source.write_text("keep")
    (tmp_path / "soft.txt").symlink_to(source)
    os.link(source, tmp_path / "hard.txt")
    for target in ("in.txt", "soft.txt", "hard.txt", "./in.txt"):
        with pytest.raises(PaloozaError, match="would overwrite the input"):
            with atomic_path(tmp_path / target, [source]):
                pytest.fail("the body must not run")
    assert source.read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hard.txt", "in.txt", "soft.txt"]
