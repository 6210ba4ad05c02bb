"""The numba thread count of a run, chosen from measured step times (``--threads auto``).

A step runs a few dozen parallel regions (one per kernel call, several per pressure
iteration), and each region waits for its slowest thread. When another process keeps one of
the cores busy, the thread on that core is preempted and every region waits for it: two
threads can then be many times slower than one. No fixed setting serves both a quiet and a
busy machine, so the run measures: every so often it runs a few steps with each candidate
thread count, interleaved, and keeps the one with the least wall time per pressure iteration
(the total over its probe steps, so that the rare, very slow steps of a preempted thread
count in full: a median would hide them). While the choice holds, the probes come at
doubling intervals. The results do not depend on the thread count (the parallel loops are
gather-style: docs/benchmarks.md), so switching between steps changes nothing but the wall
time.
"""

from __future__ import annotations

import numba


def candidates(most: int) -> list[int]:
    """1, the powers of two below ``most``, and ``most``."""
    out = {1, most}
    k = 2
    while k < most:
        out.add(k)
        k *= 2
    return sorted(out)


class ThreadTuner:
    """Chooses the thread count step by step (module docstring).

    Call ``next()`` before a step (it sets numba's thread count and returns it) and
    ``record(seconds, iterations)`` after it.
    """

    PROBE_STEPS = 4  # steps per candidate in one probe, interleaved
    FIRST_PERIOD = 50  # [steps] between the end of one probe and the next, at first
    LONGEST_PERIOD = 3200  # [steps] at most; the period doubles while the choice holds

    def __init__(self, most: int):
        self.candidates = candidates(max(1, int(most)))
        self.choice = self.candidates[-1]
        self.period = self.FIRST_PERIOD
        self.left = 0  # exploiting steps left before the next probe
        self.queue: list[int] = []
        self.samples: dict[int, list[float]] = {}
        self.current = self.choice
        self.probing = False  # the step being run is a probe step
        self.probes = 0  # probes finished
        if len(self.candidates) > 1:
            self._start_probe()

    def _start_probe(self) -> None:
        self.queue = [c for _ in range(self.PROBE_STEPS) for c in self.candidates]
        self.samples = {c: [] for c in self.candidates}

    def next(self) -> int:
        self.probing = bool(self.queue)
        self.current = self.queue.pop(0) if self.probing else self.choice
        numba.set_num_threads(self.current)
        return self.current

    def record(self, seconds: float, iterations: int) -> None:
        if not self.probing:
            self.left -= 1
            if self.left <= 0 and len(self.candidates) > 1:
                self._start_probe()
            return
        self.samples[self.current].append((seconds, 1 + max(int(iterations), 0)))
        if self.queue:
            return

        def cost(c):  # wall time per (iteration + 1) over the candidate's probe steps
            s = self.samples[c]
            return sum(x for x, _ in s) / sum(k for _, k in s)

        best = min(self.samples, key=cost)
        held = best == self.choice
        self.period = min(2 * self.period, self.LONGEST_PERIOD) if held else self.FIRST_PERIOD
        self.choice = best
        self.left = self.period
        self.probes += 1
