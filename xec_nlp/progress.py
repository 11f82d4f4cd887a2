"""Progress bars for long work.  Room: *utilities*.

Uses tqdm (the optional extra ``[progress]``) when it is installed and the
output is a terminal; otherwise a silent stand-in with the same interface.
"""

from __future__ import annotations

import sys


class _Silent:
    def __init__(self, *args, **kwargs):
        pass

    def update(self, n=1):
        pass

    def write(self, line):
        print(line, file=sys.stderr, flush=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def progress(total=None, desc="", enable=None, unit="it"):
    """A context manager with ``update(n)`` and ``write(line)``: a tqdm bar (time
    remaining) on a terminal, nothing otherwise (``write`` then prints the line to
    stderr).  ``enable=None`` means "if stderr is a tty"."""
    if enable is None:
        enable = sys.stderr.isatty()
    if enable:
        try:
            from tqdm import tqdm
        except ImportError:
            return _Silent()
        return _Bar(tqdm(total=total, desc=desc, unit=unit, leave=False, file=sys.stderr))
    return _Silent()


class _Bar:
    """A tqdm bar whose ``write`` prints a line above it, on stderr."""

    def __init__(self, bar):
        self.bar = bar

    def update(self, n=1):
        self.bar.update(n)

    def write(self, line):
        self.bar.write(line, file=sys.stderr)

    def __enter__(self):
        self.bar.__enter__()
        return self

    def __exit__(self, *exc):
        return self.bar.__exit__(*exc)
