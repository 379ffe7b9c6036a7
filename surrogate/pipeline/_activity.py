"""A progress indicator for work that reports no steps: the stage's name and the time so far.

The DoE and the closed-loop check count their trials under a progress bar; the
fit, the optimiser and the report do not report steps, so they get this
indicator instead: one line on stderr, ``fit: 3.2 s``, refreshed twice a second
while the work runs and cleared when it ends. Like the bars, it shows only when
stderr is a terminal, and ``--quiet`` turns it off.
"""

from __future__ import annotations

import contextlib
import threading

__all__ = ["activity"]

#: Seconds between two refreshes of the line.
REFRESH_S = 0.5


@contextlib.contextmanager
def activity(desc: str, *, enabled: bool | None = None):
    """Show ``desc`` and the elapsed time on stderr while the ``with`` block runs.

    Parameters
    ----------
    desc : str
        What is running (a stage name).
    enabled : bool, optional
        ``False``: nothing shown; ``True``: shown; ``None`` (default): shown
        when stderr is a terminal.

    Examples
    --------
    >>> with activity("fit", enabled=False):
    ...     total = sum(range(10))
    >>> total
    45
    """
    from tqdm.auto import tqdm

    bar = tqdm(total=None, desc=desc, bar_format="{desc}: {elapsed}", leave=False,
               disable=None if enabled is None else not enabled)
    done = threading.Event()

    def tick():
        while not done.wait(REFRESH_S):
            bar.refresh()

    ticker = None if bar.disable else threading.Thread(target=tick, daemon=True)
    if ticker is not None:
        ticker.start()
    try:
        yield bar
    finally:
        done.set()
        if ticker is not None:
            ticker.join()
        bar.close()
