"""Stopping a training run like Ctrl-C on SIGTERM, and on SIGINT in the background."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["stop_on_signals"]


@contextlib.contextmanager
def stop_on_signals() -> Iterator[None]:
    """While inside, SIGTERM (``kill``, batch schedulers) and SIGINT stop like Ctrl-C.

    A run started in the background (``nohup train-rl ... &``) inherits an ignored SIGINT,
    and schedulers end jobs with SIGTERM; inside this block both raise KeyboardInterrupt
    in the main thread, so the run still writes its checkpoint and outputs. The previous
    handlers are restored on the way out.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt(signal.Signals(signum).name)

    previous = {sig: signal.signal(sig, interrupt) for sig in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
