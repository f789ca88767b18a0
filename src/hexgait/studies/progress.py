"""Progress of long work: a live bar with rate and ETA on a terminal, plain periodic lines otherwise."""

from __future__ import annotations

import sys
import time
from typing import Any

_LINE_INTERVAL = 10.0  # s between plain progress lines


class Progress:
    """Counts finished points of ``total``; draws a tqdm bar on a terminal, else prints a line now and then."""

    def __init__(self, total: int, label: str, enabled: bool = True) -> None:
        self.total, self.label, self.done, self.failed = total, label, 0, 0
        self._enabled = enabled and total > 0
        self._started = self._last_line = time.perf_counter()
        self._bar = None
        if self._enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=label, unit="point", file=sys.stderr, dynamic_ncols=True)

    def advance(self, row: dict[str, Any]) -> None:
        self.done += 1
        self.failed += row.get("status") == "failed"
        if not self._enabled:
            return
        if self._bar is not None:
            self._bar.set_postfix(failed=self.failed, refresh=False)
            self._bar.update(1)
            return
        now = time.perf_counter()
        if now - self._last_line >= _LINE_INTERVAL or self.done == self.total:
            self._last_line = now
            elapsed = now - self._started
            rate = self.done / elapsed if elapsed > 0 else 0.0
            eta = (self.total - self.done) / rate if rate > 0 else float("inf")
            sys.stderr.write(
                f"{self.label}: {self.done}/{self.total} points ({self.done / self.total:.0%}), "
                f"{self.failed} failed, {rate:.2f} points/s, ETA {eta:.0f} s\n"
            )
            sys.stderr.flush()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
