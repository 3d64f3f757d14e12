"""Progress of long planning on a terminal: one tqdm bar per phase ("rooms cleared 37/96"),
shown only once the phase has lasted `DELAY_S`, and only when standard error is a terminal."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from tqdm import tqdm

DELAY_S = 2.0


class ProgressBars:
    """A `progress(phase, done, total)` callback for the planner; `enabled=False` (`--quiet`)
    shows nothing."""

    def __init__(self, enabled: bool = True, stream=None, *, delay_s: float = DELAY_S):
        self.enabled = enabled
        self.delay_s = delay_s
        self.stream = stream if stream is not None else sys.stderr
        self._bars: dict[str, tqdm] = {}

    def __call__(self, phase: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        bar = self._bars.get(phase)
        if bar is None:
            from tqdm import tqdm  # loaded with the first bar: short commands start without it

            # disable=None: tqdm shows nothing unless the stream is a terminal
            bar = tqdm(total=total, desc=phase, delay=self.delay_s, disable=None, file=self.stream, leave=False)
            self._bars[phase] = bar
        bar.total = total
        bar.update(done - bar.n)
        if done >= total:
            bar.refresh()  # the last figure, whatever the refresh interval

    def close(self) -> None:
        for bar in self._bars.values():
            bar.close()
        self._bars.clear()
