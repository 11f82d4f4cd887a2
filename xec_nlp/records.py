"""Output files that survive crashes and shared folders: append-only CSV tables, folder locks.

Room: *utilities* (outputs).  A long run writes its results as it goes; a crash
at any instant, a second run on the same folder or a resume with other options
must leave either a state that ``--resume`` completes exactly or a refusal that
names the file.  This module gives the three pieces every writer uses:

* :class:`Table`: a CSV file with its header written (and flushed) before any
  row, one physical line per row (text cells are kept on one line), each row
  flushed (and fsync'd) as it is written.  Reopened with ``resume=True`` it
  drops a torn last line (a row half written when the process died: no line
  end, or too few cells; a header cut short) and refuses what no crash of the
  writer leaves (a header that is not this table's, bytes that are not UTF-8
  text, rows damaged before the last), naming the file and the row.
* :class:`FolderLock`: an advisory lock on an output folder (``fcntl.flock`` on
  a lock file inside it).  A second writer is refused with :class:`FolderBusy`,
  which says who holds the lock; the lock dies with its process, so a killed run
  leaves none behind.
* :func:`check_manifest` (:func:`compare_manifest`, :func:`write_manifest`): the
  options that shape a run's results, stored beside them (``run.json``), so that a
  resume with other options is refused.

Nothing here knows about solvers or fits.
"""

from __future__ import annotations

import codecs
import csv
import io
import json
import os
import socket
import sys
import time

LOCK_NAME = ".xec_nlp.lock"
MANIFEST = "run.json"


class OutputError(ValueError):
    """An output file or folder cannot be used as it is (the message names it)."""


class FolderBusy(OutputError):
    """Another process holds the folder's lock."""


class Interrupted(Exception):
    """The user asked the run to stop (Ctrl-C): raised between two results, after the
    last one was written whole."""


def one_line(text) -> str:
    """``text`` as one line: line breaks become ``" / "`` (a cell must not split a row)."""
    return " / ".join(part.strip() for part in str(text).splitlines() if part.strip())


def _cell(value):
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, float) or type(value).__module__ == "numpy":
        try:
            number = float(value)             # NumPy scalars write as plain numbers
        except (TypeError, ValueError):
            return one_line(value)
        return repr(number)
    if isinstance(value, str):
        return one_line(value)
    return value


class Table:
    """An append-only CSV table (see the module docs).

    Parameters
    ----------
    path : str
        The CSV file.
    fields : sequence of str
        Its columns, in order.
    resume : bool
        Keep the rows already there (dropping a torn last line); otherwise start
        a new file.
    keep : callable, optional
        On resume, ``keep(rows)`` returns the rows to keep (rows of a unit of work
        that was cut off half-way, say); the file is rewritten without the others.
    durable : bool
        ``fsync`` after each row (an interruption of the machine, not only of
        the process, then loses nothing written).

    Attributes
    ----------
    rows : list of dict
        The rows already in the file when it was opened (``resume``), as strings.
    dropped : int
        Rows dropped on opening: a torn line, and those ``keep`` left out.
    """

    def __init__(self, path, fields, resume=False, durable=True, keep=None):
        self.path, self.fields, self.durable = str(path), tuple(fields), durable
        if os.path.isdir(self.path):
            raise OutputError(f"{self.path} is a folder, not a CSV file: remove or rename it")
        self.rows, self.dropped = ([], 0)
        if resume and os.path.exists(self.path):
            self.rows, self.dropped, size = _read_rows(self.path, self.fields)
            with open(self.path, "r+b") as fh:
                fh.truncate(size)
            if keep is not None:
                kept = keep(self.rows)
                if len(kept) < len(self.rows):
                    self.dropped += len(self.rows) - len(kept)
                    self.rows = kept
                    self._rewrite()
        elif os.path.exists(self.path):
            os.remove(self.path)
        self._fh = open(self.path, "a", newline="")
        self._writer = csv.writer(self._fh, lineterminator="\n")
        if self._fh.tell() == 0:
            self._writer.writerow(self.fields)
            self._flush()

    def _rewrite(self):
        """The file anew with the header and ``self.rows`` (written aside, then renamed)."""
        tmp = self.path + ".rewrite"
        with open(tmp, "w", newline="") as fh:
            writer = csv.writer(fh, lineterminator="\n")
            writer.writerow(self.fields)
            for row in self.rows:
                writer.writerow([_cell(row.get(name, "")) for name in self.fields])
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, self.path)

    def append(self, row: dict) -> None:
        """Write one row (missing columns empty, extra keys ignored), flushed at once."""
        self._writer.writerow([_cell(row.get(name, "")) for name in self.fields])
        self._flush()

    def _flush(self):
        self._fh.flush()
        if self.durable:
            os.fsync(self._fh.fileno())

    def close(self):
        self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _header_line(fields) -> bytes:
    """The header line :class:`Table` writes for ``fields`` (without its line end)."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="").writerow(fields)
    return buf.getvalue().encode("utf-8")


def _torn_tail_ok(tail) -> bool:
    """Whether ``tail`` (the bytes after a table's last line end) can be a line cut short:
    UTF-8 text, maybe ending inside a character, with no NUL byte."""
    if b"\0" in tail:
        return False
    try:
        codecs.getincrementaldecoder("utf-8")().decode(tail, final=False)
    except UnicodeDecodeError:
        return False
    return True


def _not_ours(path, why):
    return OutputError(f"{path} is not a CSV table written by xec_nlp ({why}): move it away "
                       "or use another output folder")


def _read_rows(path, fields):
    """``(rows, dropped, bytes to keep)`` of a table written by :class:`Table`.

    What a crash of the appending writer can leave is read as the whole rows before it:
    an empty file, a header cut short, a last line without its line end or with too few
    cells.  What no crash can leave (another header, bytes that are not UTF-8 text, a
    row damaged before the last) is an :class:`OutputError` naming the file and line."""
    with open(path, "rb") as fh:
        data = fh.read()
    lines = data.split(b"\n")
    tail = lines.pop()                       # after the last line end: a torn line, or b""
    if not lines:                            # nothing, or only a torn header
        if not _header_line(fields).startswith(tail):
            raise _not_ours(path, "its first line is not the header of this table")
        return [], int(bool(tail)), 0
    if not _torn_tail_ok(tail):
        raise _not_ours(path, "its last line is not text")
    dropped = int(bool(tail))
    try:
        text = [line.decode("utf-8") for line in lines]
    except UnicodeDecodeError:
        raise _not_ours(path, "not UTF-8 text") from None
    header = next(csv.reader([text[0].rstrip("\r")]), [])
    if tuple(header) != tuple(fields):
        missing = [name for name in fields if name not in header]
        extra = [name for name in header if name not in fields]
        what = "; ".join(part for part in (
            f"missing {', '.join(missing)}" if missing else "",
            f"not written by this run: {', '.join(extra)}" if extra else "",
            "in another order" if not (missing or extra) else "") if part)
        raise OutputError(f"{path} has other columns than this run writes ({what}; SI columns "
                          "come with --R0 --gamma; a table of another version of xec_nlp "
                          "cannot be continued): use another output folder, or run without "
                          "--resume")
    rows, keep = [], len(lines[0]) + 1
    for number, line in enumerate(text[1:], start=2):
        cells = next(csv.reader([line.rstrip("\r")]), [])
        if len(cells) != len(fields):
            if number == len(text) and not dropped and len(cells) < len(fields):
                dropped = 1                  # the last row, cut short: redo it
                break
            raise OutputError(f"{path}, line {number}: {len(cells)} cells where the header has "
                              f"{len(fields)}: the file was damaged (two runs writing it, or an "
                              "edit); repair or remove that line, or use another output folder")
        rows.append(dict(zip(fields, cells)))
        keep += len(lines[number - 1]) + 1
    return rows, dropped, keep


def read_table(path, fields=None) -> list:
    """The whole rows of a table (a torn last line is left out); ``fields``: the
    header it must have (default: whatever it has)."""
    if fields is None:
        with open(path, newline="") as fh:
            fields = next(csv.reader(fh), [])
    return _read_rows(path, fields)[0]


class FolderLock:
    """An advisory lock on an output folder, held while a run writes to it.

    ``FolderLock(folder, what)`` takes the lock or raises :class:`FolderBusy`
    naming the holder (its pid, host, command and start time, which the lock
    file records).  Released by :meth:`release`, on ``with`` exit, or when the
    process ends, however it ends.
    """

    def __init__(self, folder, what="a run"):
        self.path = os.path.join(str(folder), LOCK_NAME)
        self._fh = open(self.path, "a+")
        try:
            _lock(self._fh)
        except OSError:
            self._fh.seek(0)
            holder = self._fh.read().strip() or "another process"
            self._fh.close()
            raise FolderBusy(f"{folder} is in use by {holder}: wait for it to finish, or "
                             "use another output folder") from None
        self._fh.seek(0)
        self._fh.truncate()
        self._fh.write(f"pid {os.getpid()} on {socket.gethostname()} ({what}, started "
                       f"{time.strftime('%Y-%m-%d %H:%M:%S')})")
        self._fh.flush()

    def release(self):
        if not self._fh.closed:
            self._fh.seek(0)
            self._fh.truncate()
            _unlock(self._fh)
            self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
        return False


if sys.platform == "win32":                  # pragma: no cover - not on the project's machines
    import msvcrt

    def _lock(fh):
        fh.seek(0)
        msvcrt.locking(fh.fileno(), msvcrt.LK_NBLCK, 1)

    def _unlock(fh):
        fh.seek(0)
        msvcrt.locking(fh.fileno(), msvcrt.LK_UNLCK, 1)
else:
    import fcntl

    def _lock(fh):
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)

    def _unlock(fh):
        fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def _shown(value) -> str:
    """A manifest value for a message: a long list as its count and range."""
    if isinstance(value, list) and len(value) > 6:
        numbers = [v for v in value if isinstance(v, (int, float))]
        if len(numbers) == len(value):
            return f"{len(value)} values {min(numbers):.6g} .. {max(numbers):.6g}"
        return f"{len(value)} values"
    return repr(value)


def _difference(name, there, now) -> str:
    shown_there, shown_now = _shown(there), _shown(now)
    if shown_there == shown_now and isinstance(there, list) and isinstance(now, list):
        i = next(i for i, (a, b) in enumerate(zip(there, now)) if a != b)
        shown_there, shown_now = (f"{shown_there} with #{i + 1} = {there[i]!r}",
                                  f"#{i + 1} = {now[i]!r}")
    return f"{name} {shown_there} there, {shown_now} now"


def read_manifest(folder):
    """The options stored in ``folder/run.json`` (a dict), or ``None`` when there is none;
    an :class:`OutputError` when it cannot be read."""
    path = os.path.join(str(folder), MANIFEST)
    if not os.path.exists(path):
        return None
    try:
        with open(path) as fh:
            stored = json.load(fh)
    except (OSError, ValueError):
        stored = None
    if not isinstance(stored, dict):
        raise OutputError(f"{path} cannot be read: the run's options are unknown, so "
                          "--resume cannot tell whether its results fit; use another "
                          "output folder")
    return stored


def compare_manifest(folder, options: dict) -> None:
    """Refuse (an :class:`OutputError`, one line naming each difference) when the options
    stored in ``folder/run.json`` differ from ``options``; nothing when there is no
    manifest.  Reads only.  A name the stored manifest lacks (one written by an older
    version) is not compared: the caller's own records say whether the run fits."""
    stored = read_manifest(folder)
    if stored is None:
        return
    differ = [_difference(name, stored[name], value) for name, value in options.items()
              if name in stored and stored[name] != value]
    if differ:
        raise OutputError(f"--resume with other options than the run in {folder} "
                          f"({'; '.join(differ)}): its results would mix; use the same "
                          "options or another output folder")


def write_manifest(folder, options: dict) -> None:
    """Store ``options`` in ``folder/run.json`` (written aside, then renamed: whole or
    absent, never half written)."""
    path = os.path.join(str(folder), MANIFEST)
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(options, fh, indent=1, sort_keys=True)
        fh.write("\n")
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def check_manifest(folder, options: dict, resume: bool) -> None:
    """Store the options that shape a run's results in ``folder/run.json``, or, on a
    resume, refuse when they differ from the stored ones (naming each).

    ``options`` maps names (the command's option spellings) to JSON values.  On a resume
    of a folder without a manifest, ``options`` are stored.  (:func:`compare_manifest`
    and :func:`write_manifest` do the two halves, for a caller that checks more in
    between.)"""
    if resume and read_manifest(folder) is not None:
        compare_manifest(folder, options)
        return
    write_manifest(folder, options)


def check_folder(folder, option="--out") -> str:
    """``folder`` made (if missing) and writable, or an :class:`OutputError` naming the option."""
    folder = str(folder)
    if not folder.strip():
        raise OutputError(f"{option} is empty: give an output folder")
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise OutputError(f"{option} {folder} is a file, not a folder")
    try:
        os.makedirs(folder, exist_ok=True)
        probe = os.path.join(folder, f".xec_nlp_write_test_{os.getpid()}")
        with open(probe, "w"):
            pass
        os.remove(probe)
    except OSError as err:
        raise OutputError(f"{option} {folder} cannot be written: {err.strerror or err}") from None
    return folder

