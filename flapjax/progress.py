"""Progress of a long command: a tqdm bar on a terminal, one summary line elsewhere.

:class:`Progress` is a context manager with ``update(k)`` (k more units done)
and ``set(n)`` (n units done, e.g. simulated milliseconds).  On a terminal it
draws a tqdm bar with rate and ETA; when the stream is not a terminal (piped,
redirected, a CI log) it draws nothing while running and writes one line when
it closes: what was done, how much, in how long, and how long each stage took.
``stage(text)`` names what runs now (a hover trim, tracing and compiling, the
integration): on a terminal it is the bar's description, so a bar waiting on
a compilation says so.  ``updates`` counts the moves (the tests read it).
"""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, total, desc, *, unit="pt", stream=None, terminal=None):
        self.total, self.desc, self.unit = float(total), desc, unit
        self.stream = sys.stderr if stream is None else stream
        is_tty = getattr(self.stream, "isatty", lambda: False)
        self.terminal = bool(is_tty()) if terminal is None else bool(terminal)
        self._n, self.updates, self._t0 = 0.0, 0, time.perf_counter()
        self._bar, self._closed = None, False
        self._stages, self._stage, self._t_stage = [], None, self._t0
        if self.terminal:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=desc, unit=unit, leave=False,
                             dynamic_ncols=True, file=self.stream, mininterval=0.0)

    def stage(self, text: str) -> None:
        """Start stage ``text`` (the previous one ends and its time is kept for the summary)."""
        now = time.perf_counter()
        if self._stage is not None:
            self._stages.append((self._stage, now - self._t_stage))
        self._stage, self._t_stage = text, now
        if self._bar is not None:
            self._bar.set_description_str(f"{self.desc} ({text})")

    @property
    def n(self) -> float:
        """Units done so far; assigning it moves the bar (as with tqdm, then ``refresh()``)."""
        return self._n

    @n.setter
    def n(self, value) -> None:
        self.set(value)

    def refresh(self) -> None:
        """Redraw (tqdm's name; the bar is redrawn on every move already)."""
        if self._bar is not None:
            self._bar.refresh()

    def set(self, n) -> None:
        """``n`` units done in all (never more than the total)."""
        n = min(float(n), self.total)
        if n <= self._n:
            return
        self.update(n - self._n)

    def update(self, k=1) -> None:
        self._n += float(k)
        self.updates += 1
        if self._bar is not None:
            self._bar.update(k)

    def summary(self) -> str:
        now = time.perf_counter()
        stages = self._stages + ([(self._stage, now - self._t_stage)] if self._stage else [])
        parts = ", ".join(f"{name} {dt:.1f} s" for name, dt in stages)
        return (f"{self.desc}: {self.n:g}/{self.total:g} {self.unit} in {now - self._t0:.1f} s"
                + (f" ({parts})" if parts else ""))

    def close(self, *, summary: bool = True) -> None:
        """Remove the bar (terminal) or write the summary line (elsewhere, unless ``summary=False``)."""
        if self._closed:
            return
        self._closed = True
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif summary:
            print(self.summary(), file=self.stream, flush=True)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        self.close(summary=exc_type is None)  # an error is reported on its own line
        return False
