"""Worker processes that die with their parent and leave Ctrl-C to it.  Room: *utilities*.

A process pool's workers (``concurrent.futures.ProcessPoolExecutor``) outlive a
parent that is killed (``kill -9``, a closed terminal): they wait on a queue
that no one feeds.  :func:`init_worker`, given as the pool's ``initializer``,
makes each worker ignore SIGINT (the parent stops the run between results, see
:func:`xec_nlp.cli.common.interruptible`) and watch its parent, exiting as soon
as the parent is gone.
"""

from __future__ import annotations

import os
import signal
import threading
import time

#: how often a worker looks for its parent [s]
WATCH_EVERY = 0.5


def _watch(parent):
    while True:
        time.sleep(WATCH_EVERY)
        if os.getppid() != parent:          # the parent died: the worker was re-parented
            os._exit(1)


def init_worker(parent=None):
    """Initializer of a worker process (see the module docs); ``parent``: the pid to
    watch (default: the worker's parent when it starts)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch, args=(parent or os.getppid(),), daemon=True,
                     name="xec_nlp parent watch").start()


def process_pool(workers):
    """A ``ProcessPoolExecutor`` of ``workers`` processes with :func:`init_worker`."""
    import concurrent.futures
    return concurrent.futures.ProcessPoolExecutor(workers, initializer=init_worker,
                                                  initargs=(os.getpid(),))
