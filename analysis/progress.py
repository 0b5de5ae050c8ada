"""Progress of a long loop for the person waiting: items done, the total, and the estimated end.

    p = Progress(len(tasks), "paper_readings batch 003", stream=sys.stderr)
    for k, t in enumerate(tasks, 1):
        ...
        p.update(k)        # at most one line every `every` seconds, and always the last

prints lines such as ``paper_readings batch 003: 120/314 runs done, estimated end 10:42:07 UTC
(in 6 min)``.  The estimate is the rate so far; nothing here changes what a loop computes.
"""

from __future__ import annotations

import sys
import time
from datetime import datetime, timedelta, timezone


def clock_text(seconds: float) -> str:
    """A duration for a person: 45 s, 6 min, 2.5 h."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class Progress:
    """Items done of ``total``, printed to ``stream`` at most every ``every`` seconds (and at the end)."""

    def __init__(self, total: int, label: str, unit: str = "items", stream=None, every: float = 30.0,
                 clock=time.monotonic, now=lambda: datetime.now(timezone.utc)):
        self.total, self.label, self.unit = int(total), label, unit
        self.stream = sys.stderr if stream is None else stream
        self.every, self.clock, self.now = float(every), clock, now
        self.start = clock()
        self.last = None

    def line(self, done: int) -> str:
        """The progress line after ``done`` items."""
        head = f"{self.label}: {done}/{self.total} {self.unit} done"
        elapsed = self.clock() - self.start
        if done >= self.total:
            return f"{head} in {clock_text(elapsed)}"
        if done <= 0 or elapsed <= 0:
            return f"{head}, estimated end not known yet"
        left = elapsed / done * (self.total - done)
        end = self.now() + timedelta(seconds=left)
        return f"{head}, estimated end {end:%H:%M:%S} UTC (in {clock_text(left)})"

    def update(self, done: int) -> str | None:
        """Print the line when ``every`` seconds have passed since the last one, or at the end;
        returns what was printed (None: nothing)."""
        t = self.clock()
        if done < self.total and self.last is not None and t - self.last < self.every:
            return None
        self.last = t
        text = self.line(done)
        try:
            print(text, file=self.stream, flush=True)
        except (OSError, ValueError):  # a closed terminal: the loop goes on
            pass
        return text
