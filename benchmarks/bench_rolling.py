"""Rolling-solver throughput: one million frames against the 0.5 s target.

Prints the best of several runs for the batch solve, the scrubbing solver's build,
O(1) queries and tail edits, and a plain per-frame loop for comparison.
"""


import numpy as np
from timing import best

from palooza.geometry import quaternion as quat
from palooza.rolling import Roller, roll, step_rotations


def sequential(positions, radius):
    """The textbook loop: one world-space step product per frame."""
    n = len(positions)
    steps = step_rotations(positions, np.full(n, radius), np.tile([0.0, 1.0, 0.0], (n, 1)),
                           np.ones(n, dtype=bool))
    q = np.empty((n, 4))
    q[0] = quat.IDENTITY
    w = q[0].tolist()
    for i in range(1, n):
        a0, a1, a2, a3 = steps[i]
        b0, b1, b2, b3 = w
        w = [a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3, a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
             a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1, a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0]
        q[i] = w
    return q


def main():
    n = 1_000_000
    rng = np.random.default_rng(0)
    p = np.cumsum(rng.normal(size=(n, 3)) * [0.05, 0.005, 0.05], axis=0)
    rows = [("roll(), 1M frames", best(lambda: roll(p, 0.5)), "<= 0.5 s")]
    rows.append(("sequential Python loop, 1M frames", best(lambda: sequential(p, 0.5), 1), ""))
    rows.append(("Roller build, 1M frames", best(lambda: Roller(p, 0.5)), ""))
    roller = Roller(p, 0.5)
    rows.append(("Roller.orientation(i), per query",
                 best(lambda: [roller.orientation(i) for i in range(0, n, n // 1000)]) / 1000, ""))
    tail = p[n - 10_000:] + 0.01
    rows.append(("Roller.edit, last 10k frames", best(lambda: roller.edit(n - 10_000, tail)), ""))
    rows.append(("Roller.edit, from frame 0", best(lambda: roller.edit(0, p), 3), ""))
    print(f"{'case':38s} {'seconds':>12s}  target")
    for name, seconds, target in rows:
        print(f"{name:38s} {seconds:12.6f}  {target}")


if __name__ == "__main__":
    main()
