"""Worker process pools that never outlive their parent: the one helper of the sweep and the
error budget.

Each worker ignores SIGINT (the parent decides: Ctrl-C terminates the pool) and runs a
daemon thread that ends the worker as soon as its parent process is gone (``kill -9`` of
the parent included: the worker is re-parented and notices within ``PARENT_POLL_S``).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor

__all__ = ["PARENT_POLL_S", "worker_pool", "terminate", "init_worker"]

PARENT_POLL_S = 0.5


def _exit_with_parent(ppid: int) -> None:
    while os.getppid() == ppid:
        time.sleep(PARENT_POLL_S)
    os._exit(1)  # the parent died: nobody would collect this worker's result


def init_worker(env: dict | None = None) -> None:
    """Pool initializer: ``env`` into os.environ, SIGINT ignored, exit with the parent."""
    if env:
        os.environ.update(env)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(os.getppid(),), daemon=True).start()


def worker_pool(workers: int, *, env: dict | None = None, context: str | None = None) -> ProcessPoolExecutor:
    """A ProcessPoolExecutor of ``workers`` processes that watch their parent (``context``:
    multiprocessing start method, None = the platform default)."""
    ctx = multiprocessing.get_context(context)
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=init_worker, initargs=(env,))


def terminate(pool: ProcessPoolExecutor) -> None:
    """Cancel queued work and end the workers now (running tasks are lost)."""
    pool.shutdown(wait=False, cancel_futures=True)
    kill = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if kill is not None:
        kill()
        return
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.terminate()
