"""The progress bars every command shows on stderr (tqdm), made in one place so that they tell the
truth alike: the remaining time is shown only once it rests on a measured rate.

tqdm's own estimate divides the work left by the rate since the bar started (smoothed), so a first
item that also paid for a set-up (a numba compile, an evaluator build, a worker start) made the
estimate hours long. A bar made here counts its rate from the first time it is drawn with some
work done, so that first item is left out, and shows "measuring" in place of the remaining time
until `measured_after` more items are done after it. A bar whose total is an upper bound of the
work (it is lowered as the work turns out smaller) says "at most" before its remaining time.
"""
from __future__ import annotations

import sys

from tqdm import tqdm

#: items done, and seconds passed, after the first one seen before a remaining time is shown
MEASURED_AFTER = 2
MEASURED_SECONDS = 1.0
_LEFT = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt}"
_NO_TOTAL = "{desc}: {n_fmt} {unit}"


class Bar(tqdm):
    """tqdm whose remaining time waits for a measured rate (see the module docstring)."""

    def __init__(self, *args, measured_after: int = MEASURED_AFTER, upper_bound: bool = False,
                 amount: str | None = None, **kw):
        self._measured_after = measured_after
        self._upper_bound = upper_bound
        self._amount = amount or "{n_fmt}/{total_fmt} " + kw.get("unit", "it").strip()
        self._first = None            # (time, n) when the bar was first drawn with work done
        super().__init__(*args, **kw)

    def measured_rate(self):
        """Items per second since the first drawing with work done, once `measured_after` more
        items are done and MEASURED_SECONDS have passed after it; else None."""
        if self._first is None:
            return None
        t0, n0 = self._first
        dt = self._time() - t0
        done = self.n - n0
        if done < self._measured_after or dt < MEASURED_SECONDS:
            return None
        return done / dt

    @property
    def format_dict(self):
        d = super().format_dict
        if self._first is None and self.n > self.initial:
            self._first = (self._time(), self.n)
        rate = self.measured_rate()
        left = _LEFT.replace("{n_fmt}/{total_fmt}", self._amount) if d.get("total") else _NO_TOTAL
        if rate is None or not d.get("total") or self.n >= d["total"]:
            measuring = ", measuring the rate" if d.get("total") and self.n < d["total"] else ""
            d["bar_format"] = left + " [{elapsed}" + measuring + "{postfix}]"
        else:
            d["rate"] = rate
            bound = "at most " if self._upper_bound else ""
            d["bar_format"] = left + " [{elapsed}, " + bound + "{remaining} left, {rate_fmt}{postfix}]"
        return d


def bar(iterable=None, *, total=None, desc: str = "", unit: str = "it", enabled: bool = True,
        leave: bool = False, measured_after: int = MEASURED_AFTER, upper_bound: bool = False, **kw) -> Bar:
    """A progress bar on stderr (disabled when not `enabled`), redrawn at most every half second.
    Other keywords go to tqdm (initial, dynamic_ncols, ...)."""
    kw.setdefault("mininterval", 0.5)
    return Bar(iterable, total=total, desc=desc, unit=unit, file=sys.stderr, disable=not enabled, leave=leave,
               measured_after=measured_after, upper_bound=upper_bound, **kw)
