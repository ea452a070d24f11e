"""Progress on stderr: a tqdm bar on a terminal (done / total, rate, ETA), plain lines where
there is none, nothing with -q. The use cases report through one signature,
`progress(done, total, note)`; the library never prints."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable

# plain(done, total, note, elapsed): the line to print where no bar is shown, or None
Plain = Callable[[int, int, str, float], "str | None"]


class Reporter:
    """`desc`, `unit`: the bar's words; `delay`: seconds of work before it appears (short runs
    show nothing); `notes`: print each note as a line (a solver's messages); `postfix`: show
    the note beside the bar (a sweep's failures); `plain`: the lines of a run without a
    terminal."""

    def __init__(
        self,
        desc: str,
        unit: str,
        quiet: bool,
        *,
        delay: float = 0.0,
        notes: bool = False,
        postfix: bool = False,
        plain: Plain | None = None,
    ):
        self.desc, self.unit, self.delay = desc, unit, delay
        self.quiet, self.notes, self.postfix, self.plain = quiet, notes, postfix, plain
        self.off = quiet or not sys.stderr.isatty()
        self.bar = None
        self.started = time.perf_counter()

    def __call__(self, done: int, total: int, note: str = "") -> None:
        if self.quiet:
            return
        if self.notes and note:
            self.write(f"agile-wrist: {note}")
        if not self.off:
            self._update(done, total, note)
        elif self.plain is not None:
            line = self.plain(done, total, note, time.perf_counter() - self.started)
            if line:
                print(f"agile-wrist: {line}", file=sys.stderr, flush=True)

    def _update(self, done: int, total: int, note: str) -> None:
        if self.bar is None:
            from tqdm import tqdm

            try:  # a terminal reporting no size (some ptys) gets 80 x 24: tqdm hides bars
                size = os.get_terminal_size(sys.stderr.fileno())  # below its last row
                sized = size.columns > 0 and size.lines > 0
            except OSError:
                sized = False
            self.bar = tqdm(
                total=total,
                desc=self.desc,
                unit=self.unit,
                file=sys.stderr,
                delay=self.delay,
                dynamic_ncols=sized,
                ncols=None if sized else 80,
                nrows=None if sized else 24,
            )
        self.bar.total = total
        if self.postfix and note:
            self.bar.set_postfix_str(note, refresh=False)
        self.bar.update(done - self.bar.n)

    def frames(self, done: int, total: int) -> None:
        """The two-argument callback of the drawing and the domain functions."""
        self(done, total)

    def write(self, line: str) -> None:
        """A message line that does not break the bar."""
        if self.bar is None:
            print(line, file=sys.stderr, flush=True)
        else:
            self.bar.write(line, file=sys.stderr)

    def close(self, complete: bool = False) -> None:
        if self.bar is not None:
            if complete:
                self.bar.update(self.bar.total - self.bar.n)
            self.bar.close()


def after_a_second(text: Callable[[int, int], str], every: int = 1) -> Plain:
    """Plain lines for runs longer than a second: `text(done, total)` each `every` steps."""

    def plain(done: int, total: int, note: str, elapsed: float) -> str | None:
        return text(done, total) if elapsed > 1.0 and done % every == 0 else None

    return plain


def each_second(unit: str) -> Plain:
    """Plain lines at most once a second (and at the end): done, failures, rate, ETA."""
    last = [0.0]

    def plain(done: int, total: int, note: str, elapsed: float) -> str | None:
        if elapsed - last[0] < 1.0 and done < total:
            return None
        last[0] = elapsed
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = (total - done) / rate if rate > 0 else float("inf")
        return f"{unit} {done} / {total} done, {note}, {rate:.3g} cases/s, ETA {eta:.0f} s"

    return plain
