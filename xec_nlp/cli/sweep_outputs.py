"""``xec-sweep``'s records: ``sweep.csv`` and the profile store of a sweep.  Room: *CLI*.

What identifies a point (:func:`point_key`), the table's columns
(:func:`sweep_fields`), opening a folder's outputs anew or checking and repairing them
for ``--resume`` (:func:`open_outputs`), and the writer that appends each solved point
(:class:`_Writer`).  :mod:`.sweep` plans and runs the sweep.
"""

from __future__ import annotations

import os

from ..model.params import Params
from ..model.solution import ROW_FIELDS, SI_FIELDS
from ..records import (OutputError, Table, compare_manifest, read_manifest, read_table,
                       write_manifest)
from ..store import ProfileStore, profile_key, scan
from .common import Interrupted
from .sweep_options import RUN_FIELDS, SWEPT


def point_key(model, params) -> tuple:
    """Identity of a point in ``sweep.csv`` (what ``--resume`` skips)."""
    return (model,) + tuple(float(f"{getattr(params, name):.12g}") for name in SWEPT)


def sweep_fields(si: bool) -> tuple:
    """The columns of ``sweep.csv``: a solution's row, the run's (``RUN_FIELDS``), SI ones."""
    run = tuple(name for name in RUN_FIELDS if name not in ROW_FIELDS)
    return ROW_FIELDS + run + (SI_FIELDS if si else ())


def _row_key(path, number, r):
    """The point of one ``sweep.csv`` row (an OutputError when it does not read)."""
    try:
        return point_key(r["model"], Params(*(float(r[name]) for name in SWEPT)))
    except (ValueError, TypeError):
        raise OutputError(f"{path}, line {number}: its parameters do not read as numbers: "
                          "the file was damaged; repair or remove that line, or use another "
                          "--out") from None


def _checked_rows(path, rows, pl):
    """The points of ``sweep.csv``'s ``rows``, in order, each checked to belong to this
    run: given the same ``--n --method --elastic`` and a point of its grid (an
    OutputError, one line, naming the first that is not)."""
    planned, keys = pl.points(), []
    for number, r in enumerate(rows, start=2):
        key = _row_key(path, number, r)
        given = (r["option_n"], r["option_method"], r["elastic"])
        if given != (str(pl.n), pl.method, pl.elastic):
            raise OutputError(f"--resume: {path}, line {number}, holds a point of a run with "
                              f"--n {given[0]} --method {given[1]} --elastic {given[2]}; this "
                              f"run has --n {pl.n} --method {pl.method} --elastic {pl.elastic}: "
                              "use the same options or another --out")
        if key not in planned:
            shown = ", ".join(f"{name} = {v:g}" for name, v in zip(SWEPT, key[1:]))
            raise OutputError(f"--resume: {path}, line {number}, holds a point this run does "
                              f"not have ({key[0]}, {shown}): it was another sweep (other "
                              "values, ranges or --model); use the same options or another "
                              "--out")
        keys.append(key)
    return keys


def _consistent(csv_path, rows, index, whole, keys):
    """How many rows of ``sweep.csv``, from the first, to keep: those whose profile is whole
    in the store.  The store's index rows follow ``sweep.csv``'s one to one (each point
    appends its profile, its index row, then its CSV row), so row ``i`` keeps only if
    index row ``i`` is its profile and whole; two whole rows of other points at one
    place are no crash's doing (an OutputError)."""
    for i, (r, key) in enumerate(zip(rows, keys)):
        if i >= len(index):
            break
        want = profile_key(r["model"], *key[1:5])
        if index[i]["key"] != want:
            raise OutputError(f"--resume: {csv_path}, line {i + 2}, is the point {want} but "
                              f"line {i + 2} of profiles_index.csv is {index[i]['key']}: the "
                              "two files are not one run's records; use another --out")
    return min(len(rows), whole)


class _Repair:
    """What ``--resume`` found and kept (for its note on stderr)."""

    def __init__(self, kept, table_dropped, store_dropped):
        self.kept = kept
        self.table_dropped, self.store_dropped = table_dropped, store_dropped

    def note(self) -> str | None:
        if not (self.table_dropped or self.store_dropped):
            return None
        return (f"--resume repaired what a crash left: kept {self.kept} points, dropped "
                f"{self.table_dropped} rows of sweep.csv and {self.store_dropped} of "
                "profiles_index.csv (a torn row, a profile without its row, data lost); "
                "the points lost are solved again")


class _Writer:
    """Appends one CSV row and one profile per solved point, flushed at once; raises
    :class:`~xec_nlp.cli.common.Interrupted` after writing when Ctrl-C was pressed."""

    def __init__(self, table, store, scale, bar, quiet, stop, options=(None, None)):
        self.table, self.store, self.scale, self.bar, self.quiet = table, store, scale, bar, quiet
        self.options = options            # (--n, --method) of the run, written in every row
        self.stop = stop
        self.failed = self.written = 0

    def __call__(self, sol):
        p = sol.params
        # the profile first: the CSV row is the record that the point is done (--resume)
        self.store.append(sol.model, p.k, p.w, p.s, p.b, sol.profile)
        row = sol.as_row()
        row.setdefault("method", sol.method)
        row.update(option_n=self.options[0], option_method=self.options[1])
        if self.scale is not None:
            row.update(sol.physical_row(*self.scale))
        self.table.append(row)
        self.written += 1
        self.failed += not sol.success
        self.bar.update(1)
        if not self.quiet:
            self.bar.write(f"[{sol.model}] k={p.k:<9.4g} w={p.w:<6.4g} s={p.s:g} b={p.b:<9.4g} "
                           f"U={sol.energy:+.8f} it={sol.iterations:<3d} "
                           f"{1e3 * sol.wall_time:7.1f} ms {'ok' if sol.success else sol.status}")
        if self.stop():
            raise Interrupted


def open_outputs(pl, out, resume):
    """The folder's ``sweep.csv`` table and profile store, and the points already done
    (``pl``: the run's :class:`~xec_nlp.cli.sweep.Plan`).

    On ``resume`` everything is checked first, reading only (the caller holds the
    folder's lock): other options than the stored run's (``run.json``, and each row's
    own), a point outside this run's grid, a file no crash can leave (another header,
    not UTF-8, a row damaged before the last, an index whose rows do not follow one
    another) are an :class:`~xec_nlp.records.OutputError` naming the file, and nothing is
    changed.  Then the folder is repaired to the longest consistent prefix: the rows of
    ``sweep.csv`` whose profile is whole in the store, and their profiles; everything
    after them (a torn row, a profile whose row is missing, rows whose profile was lost,
    a torn index row, data beyond the index) is cut off, so the points it held are
    solved again.  Every step only truncates a file to a prefix of itself, so a crash
    during the repair leaves a folder the next ``--resume`` repairs.

    Without ``resume`` the folder's outputs start anew (``run.json`` is removed first
    and written last, so a crash in between leaves no manifest that misdescribes the
    files).  Returns ``(table, store, done, repair)``."""
    fields = sweep_fields(pl.scale is not None)
    csv_path = os.path.join(out, "sweep.csv")
    options = pl.options()
    if os.path.isdir(csv_path):
        raise OutputError(f"{csv_path} is a folder, not a CSV file: remove or rename it")
    if not resume:
        manifest = os.path.join(out, "run.json")
        if os.path.exists(manifest):
            os.remove(manifest)
        table = Table(csv_path, fields, resume=False)
        try:
            store = ProfileStore(out, resume=False)
        except BaseException:
            table.close()
            raise
        write_manifest(out, options)
        return table, store, set(), None
    compare_manifest(out, options)
    rows = read_table(csv_path, fields) if os.path.exists(csv_path) else []
    keys = _checked_rows(csv_path, rows, pl)
    index, whole = scan(out)
    keep = _consistent(csv_path, rows, index, whole, keys)
    done = set(keys[:keep])
    table = Table(csv_path, fields, resume=True, keep=lambda found: found[:keep])
    try:
        store = ProfileStore(out, resume=True, keep=keep)
    except BaseException:
        table.close()
        raise
    if read_manifest(out) is None:
        write_manifest(out, options)
    return table, store, done, _Repair(keep, table.dropped, store.dropped)
