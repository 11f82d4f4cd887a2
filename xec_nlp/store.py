"""An append-only store of profiles: adding one costs the same at 10 or 10,000.

Room: *outputs*.  A sweep writes one ``(n + 1, 2)`` profile per point.  The
store is two files in a folder:

* ``profiles.f8``: every profile's ``(rho, z)`` rows, raw little-endian
  float64, one after the other;
* ``profiles_index.csv``: one row per profile (``key, model, k, w, s, b, n,
  offset, rows``), ``offset`` and ``rows`` locating it in ``profiles.f8``.

An append writes the data first and the index row after it, both flushed, so
an interrupted run loses at most the profile being written; reopening with
``resume=True`` cuts a partial tail off the data file.  :func:`load_profiles`
reads everything back in one call.  Nothing here knows about solvers.
"""

from __future__ import annotations

import csv
import os

import numpy as np

DATA = "profiles.f8"
INDEX = "profiles_index.csv"
INDEX_FIELDS = ("key", "model", "k", "w", "s", "b", "n", "offset", "rows")
_DTYPE = np.dtype("<f8")


def profile_key(model, k, w, s, b) -> str:
    """The name of one point's profile: ``"<model>_k<k>_w<w>_s<s>_b<b>"`` (12 digits)."""
    return f"{model}_k{float(k):.12g}_w{float(w):.12g}_s{float(s):.12g}_b{float(b):.12g}"


def _read_index(folder):
    path = os.path.join(folder, INDEX)
    if not os.path.exists(path):
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def read_index(folder) -> dict:
    """The index of a store as columns (``key``, ``model`` as strings; ``k, w, s, b`` floats;
    ``n, offset, rows`` integers), ready for ``pandas.DataFrame``."""
    rows = _read_index(folder)
    kinds = {"key": str, "model": str, "n": int, "offset": int, "rows": int}
    return {name: np.array([kinds.get(name, float)(r[name]) for r in rows])
            for name in INDEX_FIELDS}


class ProfileStore:
    """Append profiles to ``folder``; a context manager.

    Parameters
    ----------
    folder : str
        Output folder (created if missing).
    resume : bool
        Keep what is there and append after it; otherwise start empty.
    durable : bool
        ``fsync`` after every append (an interruption of the machine, not only
        of the process, then loses nothing already written).
    """

    def __init__(self, folder, resume=False, durable=True):
        os.makedirs(folder, exist_ok=True)
        self.folder = folder
        self.durable = durable
        data_path, index_path = os.path.join(folder, DATA), os.path.join(folder, INDEX)
        rows = _read_index(folder) if resume else []
        end = max((int(r["offset"]) + 2 * int(r["rows"]) for r in rows), default=0)
        if not resume:
            for path in (data_path, index_path):
                if os.path.exists(path):
                    os.remove(path)
        self.keys = {r["key"] for r in rows}
        self._data = open(data_path, "ab")
        self._data.truncate(end * _DTYPE.itemsize)     # a profile half-written when interrupted
        self._data.seek(0, os.SEEK_END)
        self._offset = end
        new_index = not os.path.exists(index_path)
        self._index = open(index_path, "a", newline="")
        self._writer = csv.writer(self._index)
        if new_index:
            self._writer.writerow(INDEX_FIELDS)
            self._index.flush()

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
        self._writer.writerow([key, model, repr(float(k)), repr(float(w)), repr(float(s)),
                               repr(float(b)), arr.shape[0] - 1, self._offset, arr.shape[0]])
        self._index.flush()
        if self.durable:
            os.fsync(self._index.fileno())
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

    A key written twice (a point re-solved) maps to its last profile.
    """
    rows = _read_index(folder)
    path = os.path.join(folder, DATA)
    if not rows:
        return {}
    data = np.fromfile(path, dtype=_DTYPE)
    out = {}
    for r in rows:
        start, m = int(r["offset"]), int(r["rows"])
        if start + 2 * m > data.size:
            raise ValueError(f"{path} ends before profile {r['key']}: the store is truncated")
        out[r["key"]] = data[start:start + 2 * m].reshape(m, 2)
    return out
