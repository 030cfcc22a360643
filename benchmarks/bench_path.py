"""Path tools: foot sliding against path curvature, retime accuracy, and timings.

Run: ``.venv/bin/python benchmarks/bench_path.py``. Timings are the best of 5 runs (the
machine is shared, so the best is the least disturbed).
"""


import numpy as np
from scipy.integrate import quad
from timing import best

from palooza.cycle import cycle_frames, retime
from palooza.geometry import quaternion as quat
from palooza.geometry.path import keyed_curve
from palooza.orient import aim
from palooza.walkcycle import feet, stance_slide

UP = np.array([0.0, 1.0, 0.0])
STRIDE, LENGTH = 1.0, 24.0


def accelerating_arc(radius, n=600):
    """Speed rising from 0.2x to 1.6x the cycle's natural speed along a circle."""
    t = np.arange(n, dtype=float)
    natural = STRIDE / LENGTH
    s = natural * (0.2 * t + 0.7 * t**2 / n)
    if np.isinf(radius):
        return np.stack((s, np.zeros(n), np.zeros(n)), axis=1)
    theta = s / radius
    return np.stack((radius * np.sin(theta), np.zeros(n), radius * (1 - np.cos(theta))), axis=1)


def slide(p, phase):
    q = aim(p, normals=UP)
    local, step = feet(phase, STRIDE, LENGTH)
    return stance_slide(p[:, None, :] + quat.rotate(q[:, None, :], local), step) / STRIDE


def foot_slide_table():
    print("Foot slide during stance, % of stride (stride 1, cycle 24 frames, duty 0.6,")
    print("feet 0.2 stride apart), accelerating 0.2x -> 1.6x natural speed")
    print(f"{'radius (strides)':>17} {'linked':>9} {'unlinked':>9}")
    for radius in (np.inf, 50.0, 20.0, 10.0, 7.0, 5.0, 3.0):
        p = accelerating_arc(radius)
        linked = slide(p, cycle_frames(p, STRIDE, LENGTH, normals=UP, wrap=False))
        unlinked = slide(p, np.arange(len(p), dtype=float))
        print(f"{radius:>17g} {100 * linked:>8.3f}% {100 * unlinked:>8.1f}%")


def measured_steps(p, src):
    """Arc length of the keyed path between consecutive source times, by adaptive quadrature."""
    velocity = keyed_curve(p).derivative()

    def speed(x):
        return float(np.linalg.norm(velocity(x)))

    return np.array([quad(speed, a, b, epsabs=1e-13, epsrel=1e-12, limit=200,
                          points=list(np.arange(np.floor(a) + 1, np.ceil(b))) or None)[0]
                     for a, b in zip(src[:-1], src[1:], strict=True)])


def retime_table():
    print("\nretime: arc length per output frame vs stride/cycle_length, measured with")
    print("scipy adaptive quadrature of the keyed path (independent of retime's Gauss rule)")
    print(f"{'keys':>6} {'ease':>5} {'frames out':>10} {'max rel. error':>15}")
    for n, ease in ((50, 0.0), (50, 6.0), (400, 0.0)):
        t = np.arange(n, dtype=float)
        theta = 4.0 * (t / n) ** 2
        p = np.stack((3 * np.cos(theta), 0.1 * np.sin(3 * theta), 2 * np.sin(theta)), axis=1)
        p *= n / 50.0
        src = retime(p, STRIDE, LENGTH, ease=ease)
        steps = measured_steps(p, src)
        cruise = steps[int(ease) + 1:-int(ease) - 1] if ease else steps[:-1]
        error = np.abs(cruise / (STRIDE / LENGTH) - 1.0).max()
        print(f"{n:>6} {ease:>5g} {len(src):>10} {error:>15.2e}")


def timing_table():
    print("\nTimings, best of 5 (ms)")
    print(f"{'frames':>8} {'aim':>8} {'aim (no normals)':>17} {'cycle_frames':>13} {'retime':>8}")
    for n in (1_000, 10_000, 100_000):
        p = accelerating_arc(10.0, n) * (600 / n)
        row = [best(lambda p=p: aim(p, normals=UP)), best(lambda p=p: aim(p)),
               best(lambda p=p: cycle_frames(p, STRIDE, LENGTH, normals=UP)),
               best(lambda p=p: retime(p, STRIDE, LENGTH))]
        print(f"{n:>8} {1e3 * row[0]:>8.1f} {1e3 * row[1]:>17.1f} {1e3 * row[2]:>13.1f} "
              f"{1e3 * row[3]:>8.1f}")


if __name__ == "__main__":
    foot_slide_table()
    retime_table()
    timing_table()
