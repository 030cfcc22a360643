"""The array types of the dent package's signatures (shapes in the names' docs)."""

from collections.abc import Sequence
from typing import TypeAlias

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

# (n, 3) float64 vertex positions.
Points: TypeAlias = NDArray[np.float64]
# (m, 3) vertex indices of triangles.
Triangles: TypeAlias = NDArray[np.intp]
# (n,) booleans over the vertices: the free (movable) ones of a fill, a region part.
Mask: TypeAlias = NDArray[np.bool_]
# Faces of any polygon mesh: an (m, k) index array or a sequence of index sequences.
Faces: TypeAlias = ArrayLike | Sequence[Sequence[int]]
# (L, M^-1) of :func:`palooza.dent.polyharmonic.fill_operators`.
Operators: TypeAlias = tuple[sp.csr_matrix, sp.dia_matrix]
# A candidate of the validated default: (base name or None, order).
Candidate: TypeAlias = tuple[str | None, int]
