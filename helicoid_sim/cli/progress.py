"""
A one-line progress bar on stderr for long runs, on a terminal only.

``Progress(total, unit, enabled)``; ``update(done)`` redraws it (at most ten times a second),
``close()`` ends its line. Disabled (not a terminal, ``--quiet``) it prints nothing, so that
a log or a pipe gets no carriage returns.

"""

import sys
import time

WIDTH = 30  # characters of the bar
REDRAW = 0.1  # s between redraws


class Progress:
    """A progress bar of total units (members, rows): done, rate, time left."""

    def __init__(self, total: int, unit: str, enabled: bool):
        self.total, self.unit, self.enabled = total, unit, enabled
        self._start = self._drawn = time.monotonic()
        self._done = 0

    @classmethod
    def on_terminal(cls, total: int, unit: str, quiet: bool = False) -> 'Progress':
        """Return a bar that shows when stderr is a terminal and quiet is false."""
        return cls(total, unit, enabled=not quiet and sys.stderr.isatty())

    def update(self, done: int) -> None:
        """Record done units finished; redraw the bar if it is due."""
        self._done = done
        now = time.monotonic()
        if self.enabled and (now - self._drawn >= REDRAW or done >= self.total):
            self._drawn = now
            sys.stderr.write('\r' + self.line(done, now - self._start))
            sys.stderr.flush()

    def line(self, done: int, elapsed: float) -> str:
        """Return the bar's text for done units after elapsed seconds."""
        filled = int(WIDTH * done / max(self.total, 1))
        rate = done / elapsed if elapsed > 0 and done else 0.0
        left = f', {(self.total - done) / rate:.0f} s left' if rate else ''
        return (f'[{"#" * filled}{"." * (WIDTH - filled)}] {done}/{self.total} {self.unit}, '
                f'{rate:.0f}/s{left}   ')

    def close(self) -> None:
        """End the bar's line (once something was drawn)."""
        if self.enabled and self._done:
            sys.stderr.write('\n')
            sys.stderr.flush()
            self.enabled = False
