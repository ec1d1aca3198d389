"""Worker processes that leave Ctrl-C and SIGTERM to the main process: it stops them, keeps what finished
and exits, instead of every worker printing its own traceback."""
from __future__ import annotations

import signal


def ignore_interrupts() -> None:
    """Pool initializer: this worker ignores SIGINT (Ctrl-C reaches the whole process group) and dies on SIGTERM
    (what the main process sends when it stops the pool), whatever handlers it inherited."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def raise_interrupt(signum, frame) -> None:
    """SIGTERM handler of the main process: stop as Ctrl-C does (KeyboardInterrupt), so the same cleanup runs."""
    raise KeyboardInterrupt(signal.Signals(signum).name)
