"""What the scripts share: timing (of calls and of batch fits), and writing the tables they print into the docs.

The scripts are modules of the ``scripts`` package, run from the checkout's root
(``python -m scripts.bench.core --repeat 5``).  A script that prints a Markdown
table takes ``--md PAGE`` (:func:`add_markdown_option`): what it prints is then
also written to that file (:func:`markdown_output`), with a first line naming the
command and the date, so that the documentation's tables are the output of the
commands that measured them (the pages include those files).
"""
from __future__ import annotations

import contextlib
import datetime
import io
import os
import shlex
import statistics
import sys
import time


def timed(func, repeat=3):
    """``(func(), median wall time [s] over repeat calls)``."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = func()
        times.append(time.perf_counter() - t0)
    return out, statistics.median(times)


def batch_walls(paths, library, folder, workers=(1, 2), **options):
    """Fit the image ``paths`` as one batch (:func:`xec_nlp.measure.batch.fit_files`) on
    each number of ``workers`` processes, ``fits<workers>.csv`` in ``folder``: yields
    ``(workers, wall time [s], results)``."""
    import concurrent.futures
    from xec_nlp.measure.batch import fit_files
    for count in workers:
        csv_path = os.path.join(folder, f"fits{count}.csv")
        t0 = time.perf_counter()
        if count == 1:
            results = fit_files(paths, library, csv_path, **options)
        else:
            with concurrent.futures.ProcessPoolExecutor(count) as pool:
                results = fit_files(paths, library, csv_path, executor=pool, **options)
        yield count, time.perf_counter() - t0, results


def add_markdown_option(parser):
    """``--md PAGE``: also write the printed output to this Markdown file."""
    parser.add_argument("--md", metavar="PAGE",
                        help="also write what is printed to this Markdown file (for the docs)")
    return parser


class _Tee(io.TextIOBase):
    def __init__(self, *streams):
        self.streams = streams

    def write(self, text):
        for stream in self.streams:
            stream.write(text)
        return len(text)

    def flush(self):
        for stream in self.streams:
            stream.flush()


@contextlib.contextmanager
def markdown_output(path, module=None):
    """Copy what is printed inside the block to ``path`` (``None``: just print).

    The file starts with an HTML comment naming the command (``python -m
    <module> <arguments>``) and the date; it is written when the block ends
    without an error, through a temporary file, so a failed or interrupted run
    leaves the previous page in place."""
    if path is None:
        yield
        return
    buffer = io.StringIO()
    old = sys.stdout
    sys.stdout = _Tee(old, buffer)
    try:
        yield
    finally:
        sys.stdout = old
    command = " ".join(["python -m", module or "scripts"] + [shlex.quote(a) for a in sys.argv[1:]])
    head = f"<!-- written by `{command}` on {datetime.date.today().isoformat()} -->\n"
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = f"{path}.tmp"
    with open(tmp, "w") as fh:
        fh.write(head + buffer.getvalue())
    os.replace(tmp, path)
