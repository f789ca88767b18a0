"""Progress of long work: a live bar with rate and ETA on a terminal, plain periodic lines otherwise."""

from __future__ import annotations

import sys
import time

_LINE_INTERVAL = 10.0  # s between plain progress lines


class Progress:
    """Counts finished items of ``total``; draws a tqdm bar on a terminal, else prints a line now and then and one
    at the end (:meth:`close`)."""

    def __init__(self, total: int, label: str, enabled: bool = True, unit: str = "point") -> None:
        self.total, self.label, self.unit, self.done, self.failed = total, label, unit, 0, 0
        self._note = ""
        self._enabled = enabled and total > 0
        self._started = self._last_line = time.perf_counter()
        self._bar = None
        if self._enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=label, unit=unit, file=sys.stderr, dynamic_ncols=True)

    def advance(self, failed: bool = False, note: str = "") -> None:
        """One more item done; ``note`` (e.g. the best value so far) is shown beside the count."""
        self.done += 1
        self.failed += failed
        self._note = note
        if not self._enabled:
            return
        if self._bar is not None:
            self._bar.set_postfix_str(f"{self.failed} failed" + (f", {note}" if note else ""), refresh=False)
            self._bar.update(1)
            return
        if time.perf_counter() - self._last_line >= _LINE_INTERVAL and self.done < self.total:
            self._line()

    def close(self, succeeded: bool = True) -> None:
        """The end of the work: its last line, unless it did not succeed (the error says what happened instead)."""
        if self._bar is not None:
            self._bar.leave = succeeded
            self._bar.close()
        elif self._enabled and succeeded and self.done:
            self._line()

    def _line(self) -> None:
        now = self._last_line = time.perf_counter()
        elapsed = now - self._started
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        sys.stderr.write(
            f"{self.label}: {self.done}/{self.total} {self.unit}s ({self.done / self.total:.0%}), "
            f"{self.failed} failed, {rate:.2f} {self.unit}s/s, ETA {eta:.0f} s"
            + (f", {self._note}" if self._note else "")
            + "\n"
        )
        sys.stderr.flush()
