"""Shared timing for the benchmark scripts: best wall time of repeated calls.

Best-of rather than mean, because the machines are shared and noise only adds time.
"""

import time


def best(fn, repeat=5):
    """The shortest wall time in seconds of ``repeat`` calls of ``fn()``."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)
