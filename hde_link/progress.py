"""A tiny progress bar for the terminal: `bar(done, total)` redraws one stderr line."""

from __future__ import annotations

import sys
import time
from typing import TextIO

WIDTH = 30
DELAY_S = 0.3  # short jobs finish before the bar would appear: no flicker


class ProgressBar:
    """Draws `label [#####.....]  45 %` on `stream`, only when it is a terminal.

    Call it as `progress(done, total)`; `close()` clears the line. Nothing is drawn during
    the first DELAY_S seconds, or at all when the stream is not a TTY (pipes, CI, tests).
    """

    def __init__(self, label: str, stream: TextIO | None = None) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self._start = time.monotonic()
        self._shown = -1

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or time.monotonic() - self._start < DELAY_S:
            return
        percent = int(100 * done / max(total, 1))
        if percent == self._shown:
            return
        self._shown = percent
        fill = WIDTH * percent // 100
        self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (WIDTH - fill)}] {percent:3d} %")
        self.stream.flush()

    def close(self) -> None:
        if self._shown >= 0:
            self.stream.write("\r" + " " * (len(self.label) + WIDTH + 10) + "\r")
            self.stream.flush()
            self._shown = -1

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
