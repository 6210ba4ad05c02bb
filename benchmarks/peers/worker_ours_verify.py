"""One lpsph verification run for the table beside PySPH's examples (JSON out).

    .venv/bin/python benchmarks/peers/worker_ours_verify.py JOB.json

Run by run_peers.py (``--cases drop,tg``) with the project's own environment, in a fresh
process with NUMBA_NUM_THREADS set. JOB keys: case (``elliptical_drop`` or
``taylor_green``), solver, resolution, threads, tmpdir. The runs and their measures are
``lpsph.studies.verify.peers.ours_drop`` and ``ours_taylor_green`` (the latter says "not
run" until our scene ``taylor_green_2d`` is registered). Prints one line
``RESULT {"row": {...}}`` (the record row, its own status inside).
"""

import json
import sys


def main(path: str) -> None:
    job = json.loads(open(path).read())
    from lpsph.studies.verify import peers

    run = {"elliptical_drop": peers.ours_drop, "taylor_green": peers.ours_taylor_green}
    row = run[job["case"]](job["solver"], job["resolution"], job["tmpdir"],
                           threads=job["threads"])
    print("RESULT " + json.dumps({"row": row}), flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
