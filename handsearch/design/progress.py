"""The progress bar of ``enumerate``'s screen and of ``search`` (on stderr, tqdm).

Its rate, and so its ETA, is measured from the end of the first update on: the first batch
(or chunk) also pays for the screen kernels' compilation (or their load from numba's
cache), the workers' start and the first imports, which the rest of the run does not, so
a rate that counted it would promise a run far longer than it is.  The bar's count and
elapsed time include the first batch; until the second, the rate and ETA show ``?``.

Examples
--------
>>> import io
>>> bar = Bar(total=10, file=io.StringIO(), mininterval=0)
>>> bar.update(4)  # the first batch: counted, not timed
True
>>> bar.n, bar.format_dict["rate"], "<?" in str(bar)
(4, None, True)
>>> bar.close()
"""

from __future__ import annotations

from tqdm import tqdm

__all__ = ["Bar"]


class Bar(tqdm):
    """A tqdm bar whose rate starts after its first update (see the module docstring)."""

    def update(self, n=1):
        if self.disable or getattr(self, "_warm", None) is not None:
            return super().update(n)
        self.n += n
        self._warm = (self.n, self._time())  # the rate counts from here
        self.last_print_n, self.last_print_t = self._warm  # the smoothed rate's first sample: the next update's
        self.refresh()
        return True

    @property
    def format_dict(self):
        d = super().format_dict
        warm = getattr(self, "_warm", None)
        if "initial" not in d or d.get("rate") is not None:  # a disabled bar's, or tqdm's smoothed rate
            return d
        if warm is None or self.n <= warm[0]:
            d["initial"] = self.n  # no rate yet: "?" (tqdm's average would count the first batch)
        else:  # tqdm's average (the bar's last frame, or no smoothed rate yet), after the first batch
            dt = self._time() - warm[1]
            d["rate"] = (self.n - warm[0]) / dt if dt > 0 else None
        return d
