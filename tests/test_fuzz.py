"""The fuzz targets (fuzz/targets.py) in the suite: the corpus seeded from the tests and
every crash the fuzzers found are replayed through them, and each target gets a short
coverage-guided atheris run (the long run is in docs/reliability.md)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

FUZZ = Path(__file__).parents[1] / "fuzz"
sys.path.insert(0, str(FUZZ))
import targets  # noqa: E402

SECONDS = 4


def _inputs(target):
    return sorted(p for folder in (targets.CORPUS, targets.CRASHES)
                  for p in (folder / target).glob("*") if p.is_file())


READERS = targets.NAMES


@pytest.mark.parametrize("target", READERS)
def test_every_seed_and_every_crash_found_is_handled(target):
    inputs = _inputs(target)
    assert inputs, f"no corpus for {target}"
    for path in inputs:
        targets.TARGETS[target](path.read_bytes())


def test_a_short_coverage_guided_run_of_every_reader_finds_no_crash(tmp_path):
    pytest.importorskip("atheris")
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    for target in READERS:
        for path in _inputs(target):
            (corpus / f"{target}-{path.name}").write_bytes(
                targets.tagged(target, path.read_bytes()))
    result = subprocess.run(
        [sys.executable, str(FUZZ / "run.py"), "every", f"-max_total_time={SECONDS}",
         "-rss_limit_mb=3072", "-timeout=20", f"-artifact_prefix={tmp_path}/",
         # in CI the same mutations every run (a fixed seed), as for the property tests
         *(["-seed=1"] if os.environ.get("CI") else []), str(corpus)],
        capture_output=True, text=True, timeout=120,
        env={"PYTHONPATH": str(FUZZ.parent / "src"), "PATH": "/usr/bin:/bin"})
    found = [p.name for p in tmp_path.glob("crash-*")] + [p.name for p in
                                                          tmp_path.glob("timeout-*")]
    assert result.returncode == 0 and not found, result.stderr[-3000:]
    assert "Done " in result.stderr
