"""The stress-test table: every case of lpsph.studies.stress for every solver, as markdown.

    .venv/bin/python benchmarks/stress_table.py [--fast] [--threads N]

--fast skips the physics runs (dt above the CFL limit, the jet); the full table takes a few
minutes on 2 cores.
"""

import argparse
import time

from lpsph.studies import stress


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fast", action="store_true", help="skip the slow physics cases")
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    a = ap.parse_args()
    rows = []
    t0 = time.perf_counter()
    for _, fn in stress.all_cases(slow=not a.fast):
        for solver in stress.SOLVERS:
            rows.append(fn(solver) if a.threads is None else _with_threads(fn, solver, a.threads))
    print(stress.markdown(rows))
    print(f"\n{len(rows)} runs in {time.perf_counter() - t0:.0f} s wall")


def _with_threads(fn, solver, threads):
    from lpsph._jit import set_threads

    set_threads(threads)
    return fn(solver)


if __name__ == "__main__":
    main()
