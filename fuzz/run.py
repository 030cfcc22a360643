"""Coverage-guided fuzzing of one target of fuzz/targets.py with atheris (libFuzzer).

    python fuzz/run.py TARGET [libFuzzer options] [CORPUS_DIR ...]

e.g. ``python fuzz/run.py ply -max_total_time=3600 fuzz/corpus/ply`` (see
docs/reliability.md). A crash is written as ``crash-<sha1>`` (``-artifact_prefix=``);
move it into fuzz/crashes/TARGET/ once fixed, and the suite replays it.
"""

import sys

import atheris

with atheris.instrument_imports(include=["palooza"]):
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
    import targets


def main():
    name, argv = sys.argv[1], [sys.argv[0], *sys.argv[2:]]
    if name not in targets.TARGETS:
        sys.exit(f"unknown target {name!r}; choose from {', '.join(targets.TARGETS)}")
    atheris.Setup(argv, targets.TARGETS[name])
    atheris.Fuzz()


if __name__ == "__main__":
    main()
