"""A dependency-free progress bar for long batch runs."""

from __future__ import annotations

import sys
import time

class Progress:
    """A one-line progress bar on stderr (tqdm is not required): redrawn in place on a
    terminal, one line per 10 % otherwise; silent when ``enabled`` is False."""

    def __init__(self, label: str = "sweep", enabled: bool = True, stream=None) -> None:
        self.label, self.enabled = label, enabled
        self.stream = stream or sys.stderr
        self.start = time.monotonic()
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self._last = -1

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        frac = min(1.0, done / total) if total else 1.0
        tenth = int(frac * 10)
        if not self.tty and tenth == self._last:
            return
        self._last = tenth
        elapsed = time.monotonic() - self.start
        eta = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(frac * 30) + "." * (30 - int(frac * 30))
        line = f"{self.label}: [{bar}] {frac:6.1%} {elapsed:6.1f} s, ETA {eta:5.1f} s"
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        if self.tty and frac >= 1.0:
            self.stream.write("\n")
        self.stream.flush()
