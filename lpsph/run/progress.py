"""A run's progress over simulated time, with its ETA, on stderr (``lpsph run --progress``)."""

from __future__ import annotations

import sys
import time


class Progress:
    """Progress over simulated time with its ETA, on stderr.

    enabled None: only when stderr is a terminal; True: always. On a terminal it is a tqdm
    bar; to a file or pipe it is one plain line at most every 10 s, and one at the end.
    """

    LOG_EVERY = 10.0  # [s] wall time between lines when stderr is not a terminal

    def __init__(self, t_end: float, enabled: bool | None):
        self.t_end = t_end
        self.enabled = sys.stderr.isatty() if enabled is None else bool(enabled)
        self.bar = None
        self.t0 = self.last = time.perf_counter()
        if self.enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=t_end, unit="s", file=sys.stderr, dynamic_ncols=True,
                            mininterval=0.25, leave=True,
                            bar_format="{l_bar}{bar}| t={n:.4f}/{total:g} s{postfix} "
                                       "[{elapsed}<{remaining}]")

    def update(self, t: float, step: int, final: bool = False) -> None:
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.n = min(t, self.t_end)
            self.bar.set_postfix_str(f"step {step}", refresh=False)
            if final:
                self.bar.close()
            else:
                self.bar.update(0)  # redraws when mininterval has passed
            return
        now = time.perf_counter()
        if not final and now - self.last < self.LOG_EVERY:
            return
        from tqdm import tqdm

        self.last = now
        frac = min(max(t / self.t_end, 0.0), 1.0) if self.t_end > 0 else 1.0
        el = now - self.t0
        eta = tqdm.format_interval(el * (1 - frac) / frac) if frac > 0 else "?"
        sys.stderr.write(f"{100 * frac:5.1f}% t={t:.4f}/{self.t_end:g} s step {step} "
                         f"elapsed {tqdm.format_interval(el)} ETA {eta}\n")
        sys.stderr.flush()
