"""Ctrl-C between steps: SIGINT sets a flag that the time loop checks.

An interrupt that lands while a Numba kernel calls back into Python surfaces as a
``SystemError`` ("returned a result with an exception set") instead of
KeyboardInterrupt, and one that lands between two statements of a step's bookkeeping
leaves the state half updated. So inside :meth:`gsph.Simulation.run` the first Ctrl-C only
asks the loop to stop after the current step; a second one stops the step at once, but
only while the step can still restore its starting state.
"""
import signal
import sys
import threading

__all__ = ["DeferredInterrupt", "caused_by_interrupt"]


class DeferredInterrupt:
    """Context manager that defers SIGINT (main thread only; elsewhere it does nothing).

    Attributes
    ----------
    requested : bool
        A Ctrl-C arrived: stop at the next step boundary.
    abortable : bool
        Set by the step while it can restore its state: a second Ctrl-C then raises
        KeyboardInterrupt at once.
    """

    def __init__(self):
        self.requested = False
        self.abortable = False
        self._previous = None

    def _handler(self, signum, frame):
        if self.requested and self.abortable:
            raise KeyboardInterrupt
        if not self.requested:
            print("gsph: interrupt received, stopping after this step (Ctrl-C again stops "
                  "the step at once)", file=sys.stderr, flush=True)
        self.requested = True

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
        return False


def caused_by_interrupt(err):
    """Whether ``err`` is, or was raised from, a KeyboardInterrupt."""
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, KeyboardInterrupt):
            return True
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return False
