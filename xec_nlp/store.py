"""An append-only store of profiles: adding one costs the same at 10 or 10,000.

Room: *utilities* (outputs).  A sweep writes one ``(n + 1, 2)`` profile per
point.  The store is two files in a folder:

* ``profiles.f8``: every profile's ``(rho, z)`` rows, raw little-endian
  float64, one after the other;
* ``profiles_index.csv``: one row per profile (``key, model, k, w, s, b, n,
  offset, rows``), ``offset`` and ``rows`` locating it in ``profiles.f8``
  (a :class:`~xec_nlp.records.Table`).

An append writes the data first and the index row after it, both flushed, so
an interrupted run loses at most the profile being written.  What a crash (or a
copy cut short, a full disk) leaves is a prefix of each file, cut at any byte;
reopening with ``resume=True`` keeps the longest consistent prefix: the index's
whole rows (a torn last row is dropped; an empty or lost index has none) whose
profiles are whole in the data file, in the order written, and cuts off
everything after them (a profile written but not indexed, index rows whose data
were lost).  :attr:`ProfileStore.dropped` counts the index rows dropped; the
caller writes their profiles again.  What no crash of this writer can leave (an index with another
header, not UTF-8 text, a damaged row before the last, offsets that do not follow
one another) is refused with an :class:`~xec_nlp.records.OutputError` naming the
file, and nothing is changed.  :func:`load_profiles` reads everything back in one
call (and refuses a data file shorter than its index).  Nothing here knows about
solvers.
"""

from __future__ import annotations

import os

import numpy as np

from .records import OutputError, Table, read_table

DATA = "profiles.f8"
INDEX = "profiles_index.csv"
INDEX_FIELDS = ("key", "model", "k", "w", "s", "b", "n", "offset", "rows")
_DTYPE = np.dtype("<f8")


def profile_key(model, k, w, s, b) -> str:
    """The name of one point's profile: ``"<model>_k<k>_w<w>_s<s>_b<b>"`` (12 digits)."""
    return f"{model}_k{float(k):.12g}_w{float(w):.12g}_s{float(s):.12g}_b{float(b):.12g}"


def _extents(rows, path) -> list:
    """``(offset, values)`` of each index row, checked to follow one another from 0 (an
    :class:`~xec_nlp.records.OutputError` naming the line where they do not)."""
    out, end = [], 0
    for number, r in enumerate(rows, start=2):
        try:
            offset, count = int(r["offset"]), int(r["rows"])
        except (TypeError, ValueError):
            raise OutputError(f"{path}, line {number}: offset {r['offset']!r} and rows "
                              f"{r['rows']!r} are not whole numbers: the index is damaged "
                              "(use another output folder)") from None
        if offset != end or count < 1:
            raise OutputError(f"{path}, line {number}: a profile of {count} rows at offset "
                              f"{offset} where the one before ends at {end}: this index was "
                              "not written by ProfileStore (use another output folder)")
        out.append((offset, 2 * count))
        end = offset + 2 * count
    return out


def _index_rows(folder):
    """The whole rows of a store's index ([] when there is none)."""
    path = os.path.join(folder, INDEX)
    return read_table(path, INDEX_FIELDS) if os.path.exists(path) else []


def scan(folder) -> tuple:
    """``(rows, whole)``: the whole rows of a store's index (strings, as written) and how
    many of them, from the first, have their profile whole in the data file.  Reads only;
    an :class:`~xec_nlp.records.OutputError` names a file no crash can leave."""
    folder = str(folder)
    rows = _index_rows(folder)
    data_path = os.path.join(folder, DATA)
    size = os.path.getsize(data_path) // _DTYPE.itemsize if os.path.exists(data_path) else 0
    whole = 0
    for offset, count in _extents(rows, os.path.join(folder, INDEX)):
        if offset + count > size:
            break
        whole += 1
    return rows, whole


def _end(rows) -> int:
    """The values of ``profiles.f8`` the (checked) index ``rows`` account for."""
    return sum(2 * int(r["rows"]) for r in rows)


def read_index(folder) -> dict:
    """The index of a store as columns (``key``, ``model`` as strings; ``k, w, s, b`` floats;
    ``n, offset, rows`` integers), ready for ``pandas.DataFrame``."""
    rows = _index_rows(str(folder))
    kinds = {"key": str, "model": str, "n": int, "offset": int, "rows": int}
    return {name: np.array([kinds.get(name, float)(r[name]) for r in rows])
            for name in INDEX_FIELDS}


def check_resumable(folder) -> set:
    """The keys of the profiles a resume of ``folder`` keeps (reads only; see
    :func:`scan`).  Data shorter than the index or a lost index are no longer refused:
    the profiles they lost are simply not kept."""
    rows, whole = scan(folder)
    return {r["key"] for r in rows[:whole]}


class ProfileStore:
    """Append profiles to ``folder``; a context manager.

    Parameters
    ----------
    folder : str
        Output folder (created if missing).
    resume : bool
        Keep what is there and append after it: the longest consistent prefix (see the
        module docs), the rest cut off; otherwise start empty.
    durable : bool
        ``fsync`` after every append (an interruption of the machine, not only
        of the process, then loses nothing already written).
    keep : int, optional
        On ``resume``, keep at most this many profiles, the first ones written (the
        caller's own record says only these are done).

    Attributes
    ----------
    keys : set of str
        The keys stored (kept on opening, and appended since).
    kept : int
        Profiles kept on opening.
    dropped : int
        Index rows dropped on opening: a torn last row, rows whose data were lost,
        rows beyond ``keep``.

    Raises
    ------
    xec_nlp.records.OutputError
        On ``resume``, when the index is not one this class writes (see the module docs).

    Notes
    -----
    A resume used to refuse a data file shorter than its index and an index lost
    while data remained; it now keeps the profiles that are whole and drops the
    others (``dropped`` counts them), since a crash or a full disk can leave both.
    ``keep`` and the attributes ``kept`` and ``dropped`` are new.
    """

    def __init__(self, folder, resume=False, durable=True, keep=None):
        folder = str(folder)
        os.makedirs(folder, exist_ok=True)
        self.folder, self.durable = folder, durable
        data_path, index_path = os.path.join(folder, DATA), os.path.join(folder, INDEX)
        if resume:
            rows, whole = scan(folder)          # refuses a store no crash leaves, first
            count = whole if keep is None else max(0, min(whole, int(keep)))
            self._index = Table(index_path, INDEX_FIELDS, resume=True, durable=durable,
                                keep=lambda found: found[:count])
            kept = self._index.rows
            self.dropped = self._index.dropped
        else:
            if os.path.exists(data_path):
                os.remove(data_path)
            self._index = Table(index_path, INDEX_FIELDS, resume=False, durable=durable)
            kept, self.dropped = [], 0
        end = _end(kept)
        self.kept = len(kept)
        self.keys = {r["key"] for r in kept}
        self._data = open(data_path, "ab")
        self._data.truncate(end * _DTYPE.itemsize)     # profiles not (or no longer) indexed
        self._data.flush()
        if durable:
            os.fsync(self._data.fileno())
        self._data.seek(0, os.SEEK_END)
        self._offset = end

    def append(self, model, k, w, s, b, profile) -> str:
        """Store one profile (``(m, 2)`` array of ``(rho, z)``); returns its key."""
        arr = np.ascontiguousarray(profile, dtype=_DTYPE)
        if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1:
            raise ValueError(f"a profile is an (m, 2) array of (rho, z), m >= 1, got shape "
                             f"{arr.shape}")
        key = profile_key(model, k, w, s, b)
        self._data.write(arr.tobytes())
        self._data.flush()
        if self.durable:
            os.fsync(self._data.fileno())
        self._index.append({"key": key, "model": model, "k": float(k), "w": float(w),
                            "s": float(s), "b": float(b), "n": arr.shape[0] - 1,
                            "offset": self._offset, "rows": arr.shape[0]})
        self._offset += arr.size
        self.keys.add(key)
        return key

    def close(self):
        self._data.close()
        self._index.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def load_profiles(folder) -> dict:
    """Every stored profile of ``folder`` as ``{key: (m, 2) array}``, in the order written.

    A key written twice (a point re-solved) maps to its last profile; a torn last
    index row (a run killed while writing it) is left out.  A data file shorter
    than its index (profiles lost: a full disk, a copy cut short) is an
    :class:`~xec_nlp.records.OutputError` (a ValueError) naming it; reopening the
    store with ``ProfileStore(folder, resume=True)`` keeps the whole profiles
    (``xec-sweep --resume`` also solves the lost points again).
    """
    folder = str(folder)
    rows, whole = scan(folder)
    if whole < len(rows):
        data_path = os.path.join(folder, DATA)
        size = os.path.getsize(data_path) if os.path.exists(data_path) else 0
        raise OutputError(f"{data_path} holds {size // _DTYPE.itemsize} values but "
                          f"{os.path.join(folder, INDEX)} needs {_end(rows)}: the data file is "
                          f"truncated (a full disk, a copy interrupted): {len(rows) - whole} "
                          "profiles are lost; ProfileStore(folder, resume=True) keeps the "
                          f"{whole} whole ones")
    if not rows:
        return {}
    end = _end(rows)
    data = np.fromfile(os.path.join(folder, DATA), dtype=_DTYPE, count=end)
    out = {}
    for r in rows:
        start, m = int(r["offset"]), int(r["rows"])
        out[r["key"]] = data[start:start + 2 * m].reshape(m, 2)
    return out
