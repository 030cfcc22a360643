"""Agreement with OpenSubdiv 3.5 per test mesh: the accuracy table of palooza.subdiv.

For every case of tests/reference/meshes.py: max position error over the bounding-box
diagonal and max relative derivative error, on a 7 x 7 grid per ptex face (corners and
points 1e-4 from the edges included), against tests/reference/osd_eval.cpp
(RefineAdaptive level 10, Gregory end caps, PatchMap + EvaluateBasis).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.reference import meshes, osd  # noqa: E402
from tests.reference.compare import agreement  # noqa: E402


def main():
    why = osd.available()
    if why:
        print(f"OpenSubdiv reference unavailable: {why}")
        return
    print(f"{'mesh':28s} {'locations':>10s} {'max |dP| / diag':>16s} {'max rel dP/du,dv':>17s}")
    for name, kwargs in meshes.cases().items():
        pos, deriv, n = agreement(kwargs)
        print(f"{name:28s} {n:10d} {pos:16.1e} {deriv:17.1e}")


if __name__ == "__main__":
    main()
