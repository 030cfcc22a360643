"""The array types of the dent package's signatures, beside :mod:`palooza.polymesh`'s
(``Faces``, ``Mask``, ``Ints`` for triangles)."""

from typing import TypeAlias

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from palooza.polymesh import Faces, Ints, Mask

__all__ = ["Candidate", "Faces", "Mask", "Operators", "Points", "Triangles"]

# (n, 3) float64 vertex positions.
Points: TypeAlias = NDArray[np.float64]
# (m, 3) vertex indices of triangles.
Triangles: TypeAlias = Ints
# (L, M^-1) of :func:`palooza.dent.polyharmonic.fill_operators`.
Operators: TypeAlias = tuple[sp.csr_matrix, sp.dia_matrix]
# A candidate of the validated default: (base name or None, order).
Candidate: TypeAlias = tuple[str | None, int]
