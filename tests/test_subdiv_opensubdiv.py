"""palooza's Catmull-Clark limit surface agrees with OpenSubdiv 3.5 on every feature.

The reference is tests/reference/osd_eval.cpp built against libosd-dev: adaptive
refinement to level 10, Gregory end caps, boundary options matched.
"""

import pytest

from tests.reference import meshes, osd

why = osd.available()
pytestmark = pytest.mark.skipif(why is not None, reason=f"OpenSubdiv reference: {why}")

CASES = meshes.cases()


@pytest.mark.parametrize("name", list(CASES))
def test_limit_surface_matches_opensubdiv(name):
    from tests.reference.compare import agreement

    pos, deriv, n = agreement(CASES[name])
    assert n > 0
    assert pos < 1e-5, f"{name}: position error {pos:.2e} of the diagonal"
    assert deriv < 1e-3, f"{name}: derivative relative error {deriv:.2e}"
