"""An append-only store of profiles: adding one costs the same at 10 or 10,000.

Room: *utilities* (outputs).  A sweep writes one ``(n + 1, 2)`` profile per
point.  The store is two files in a folder:

* ``profiles.f8``: every profile's ``(rho, z)`` rows, raw little-endian
  float64, one after the other;
* ``profiles_index.csv``: one row per profile (``key, model, k, w, s, b, n,
  offset, rows``), ``offset`` and ``rows`` locating it in ``profiles.f8``
  (a :class:`~xec_nlp.records.Table`).

An append writes the data first and the index row after it, both flushed, so
an interrupted run loses at most the profile being written.  Reopening with
``resume=True`` checks the two against each other: a torn last index row is
dropped, data beyond the last indexed profile (written, not yet indexed) is cut
off, and data *shorter* than the index says (a disk that filled, a copy cut
short) or an index lost while data remain is refused with an
:class:`~xec_nlp.records.OutputError` naming the file, never padded.
:func:`load_profiles` reads everything back in one call.  Nothing here knows
about solvers.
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


def _extent(rows, path) -> int:
    """Values of ``profiles.f8`` the index rows account for (an OutputError on a bad row)."""
    end = 0
    for number, r in enumerate(rows, start=2):
        try:
            offset, count = int(r["offset"]), int(r["rows"])
        except (TypeError, ValueError):
            raise OutputError(f"{path}, line {number}: offset {r['offset']!r} and rows "
                              f"{r['rows']!r} are not whole numbers: the index is damaged") from None
        end = max(end, offset + 2 * count)
    return end


def _checked(folder, rows):
    """The data file's size against its index: the number of values to keep, or an
    OutputError naming what is missing."""
    data_path, index_path = os.path.join(folder, DATA), os.path.join(folder, INDEX)
    end = _extent(rows, index_path)
    size = os.path.getsize(data_path) if os.path.exists(data_path) else None
    if end and size is None:
        raise OutputError(f"{data_path} is missing but {index_path} lists {len(rows)} profiles: "
                          "the store cannot be resumed (use another output folder)")
    if size is not None and size < end * _DTYPE.itemsize:
        raise OutputError(f"{data_path} holds {size // _DTYPE.itemsize} values but {index_path} "
                          f"needs {end}: the data file is truncated (a full disk, a copy "
                          "interrupted); the store cannot be resumed (use another output folder)")
    return end


def _index_rows(folder):
    """The whole rows of a store's index ([] when there is none)."""
    path = os.path.join(folder, INDEX)
    return read_table(path, INDEX_FIELDS) if os.path.exists(path) else []


def read_index(folder) -> dict:
    """The index of a store as columns (``key``, ``model`` as strings; ``k, w, s, b`` floats;
    ``n, offset, rows`` integers), ready for ``pandas.DataFrame``."""
    rows = _index_rows(str(folder))
    kinds = {"key": str, "model": str, "n": int, "offset": int, "rows": int}
    return {name: np.array([kinds.get(name, float)(r[name]) for r in rows])
            for name in INDEX_FIELDS}


def check_resumable(folder) -> set:
    """The keys of the profiles a resume of ``folder`` keeps, after checking the store
    (reads only): an :class:`~xec_nlp.records.OutputError` naming the file when the
    index was lost while data remain, or the data are shorter than the index says."""
    folder = str(folder)
    data_path, index_path = os.path.join(folder, DATA), os.path.join(folder, INDEX)
    lost = not os.path.exists(index_path) or not os.path.getsize(index_path)
    if lost and os.path.exists(data_path) and os.path.getsize(data_path):
        raise OutputError(f"{index_path} is missing or empty but {data_path} holds "
                          f"{os.path.getsize(data_path)} bytes of profiles: the index was lost "
                          "and the store cannot be resumed (use another output folder)")
    rows = _index_rows(folder)
    _checked(folder, rows)
    return {r["key"] for r in rows}


class ProfileStore:
    """Append profiles to ``folder``; a context manager.

    Parameters
    ----------
    folder : str
        Output folder (created if missing).
    resume : bool
        Keep what is there and append after it (checked first, see the module
        docs); otherwise start empty.
    durable : bool
        ``fsync`` after every append (an interruption of the machine, not only
        of the process, then loses nothing already written).

    Raises
    ------
    xec_nlp.records.OutputError
        On ``resume``, when the data and the index disagree beyond a torn tail.
    """

    def __init__(self, folder, resume=False, durable=True):
        folder = str(folder)
        os.makedirs(folder, exist_ok=True)
        self.folder, self.durable = folder, durable
        data_path, index_path = os.path.join(folder, DATA), os.path.join(folder, INDEX)
        if resume:
            check_resumable(folder)
            self._index = Table(index_path, INDEX_FIELDS, resume=True, durable=durable)
            end = _checked(folder, self._index.rows)
        else:
            if os.path.exists(data_path):
                os.remove(data_path)
            self._index = Table(index_path, INDEX_FIELDS, resume=False, durable=durable)
            end = 0
        self.keys = {r["key"] for r in self._index.rows}
        self._data = open(data_path, "ab")
        self._data.truncate(end * _DTYPE.itemsize)     # a profile written but not indexed
        self._data.seek(0, os.SEEK_END)
        self._offset = end

    def append(self, model, k, w, s, b, profile) -> str:
        """Store one profile (``(m, 2)`` array of ``(rho, z)``); returns its key."""
        arr = np.ascontiguousarray(profile, dtype=_DTYPE)
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise ValueError(f"a profile is an (m, 2) array of (rho, z), got shape {arr.shape}")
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
    than its index is a ValueError naming it.
    """
    folder = str(folder)
    rows = _index_rows(folder)
    if not rows:
        return {}
    end = _checked(folder, rows)
    data = np.fromfile(os.path.join(folder, DATA), dtype=_DTYPE, count=end)
    out = {}
    for r in rows:
        start, m = int(r["offset"]), int(r["rows"])
        out[r["key"]] = data[start:start + 2 * m].reshape(m, 2)
    return out
