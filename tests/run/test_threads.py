"""The thread tuner: it keeps the thread count with the least measured time per step."""

import numba
import pytest

from lpsph.run.threads import ThreadTuner, candidates


def test_candidates():
    assert candidates(1) == [1]
    assert candidates(2) == [1, 2]
    assert candidates(6) == [1, 2, 4, 6]


def drive(tuner, cost, steps):
    """Run `steps` steps whose wall time is cost(threads, step); return the threads used."""
    used = []
    for k in range(steps):
        n = tuner.next()
        used.append(n)
        tuner.record(cost(n, k), iterations=3)
    return used


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_follows_the_faster_count_and_backs_off_while_it_holds():
    t = ThreadTuner(2)
    # a busy machine for the first 400 steps: 2 threads 10x slower; then quiet: 2 threads faster
    def cost(n, k):
        return (1.0 if n == 1 else 10.0) if k < 400 else (1.0 if n == 1 else 0.6)

    used = drive(t, cost, 2000)
    assert used[:8] == [1, 2, 1, 2, 1, 2, 1, 2]  # the first probe, interleaved
    busy = used[8:400]
    assert busy.count(2) <= 3 * 4  # only probe steps ran with 2 threads while it was slow
    assert t.choice == 2 and used[-1] == 2  # quiet again: back to 2
    assert t.probes >= 4 and t.period <= ThreadTuner.LONGEST_PERIOD
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_periods_double_while_the_choice_holds():
    t = ThreadTuner(2)
    drive(t, lambda n, k: 1.0 / n, 1000)  # more threads always faster
    assert t.choice == 2
    assert t.period > ThreadTuner.FIRST_PERIOD * 2
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
