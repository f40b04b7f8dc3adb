"""A small stage timer and progress display (stderr), silent when asked."""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

__all__ = ["StageTimer"]


@dataclass
class StageTimer:
    """Times named stages and prints one line per stage (live item counts on a TTY).

    Attributes
    ----------
    timings : dict of str to float
        Wall time of each finished stage [s].
    """

    quiet: bool = False
    timings: dict[str, float] = field(default_factory=dict)
    stream: object = None

    @property
    def _out(self):
        return self.stream or sys.stderr

    @property
    def _live(self) -> bool:
        return not self.quiet and hasattr(self._out, "isatty") and self._out.isatty()

    @contextmanager
    def stage(self, name: str):
        if self._live:
            self._out.write(f"  {name:<28s} ...")
            self._out.flush()
        start = time.perf_counter()
        try:
            yield self
        except BaseException:
            if not self.quiet:
                self._out.write(f"\r  {name:<28s} failed\n")
            raise
        elapsed = time.perf_counter() - start
        self.timings[name] = elapsed
        if not self.quiet:
            self._out.write(f"\r  {name:<28s} {elapsed:8.2f} s\n")
            self._out.flush()

    def item(self, name: str, done: int, total: int) -> None:
        """Show ``done/total`` on the current stage's line (TTY only)."""
        if self._live:
            self._out.write(f"\r  {name:<28s} {done}/{total}")
            self._out.flush()
