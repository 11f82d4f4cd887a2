"""Cost of writing one sweep point as the sweep grows: the profile store against the old
``profiles.npz`` rewrite, measured in the same run.

    python -m scripts.bench.store [--points 10000] [--n 200]

For the store: the full per-point write of ``xec-sweep`` (its CSV row, fsync'd, and its
profile appended to the store, fsync'd) timed point by point over one sweep of
``--points`` points; the table gives the median over the 10 points ending at 10, 1,000
and 10,000.  For the baseline (what ``xec-sweep`` did before: ``np.savez`` of every
profile after each point): one rewrite of an archive already holding that many profiles
(median of 3).  Sizes are what an n = 200 sweep writes (201 x 2 floats a profile).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time

import numpy as np

import xec_nlp
from xec_nlp.cli.sweep import _Writer
from xec_nlp.progress import progress
from xec_nlp.model.solution import ROW_FIELDS


def store_timings(folder, points, n):
    os.makedirs(folder)
    base = xec_nlp.solve_tea(1.0, 1.95, n_profile=n)
    writer = _Writer(folder, ROW_FIELDS, None, False, progress(enable=False), quiet=True)
    times = np.empty(points)
    try:
        for i in range(points):
            sol = dataclasses.replace(base, params=xec_nlp.Params(1.0 + 1e-4 * i, 1.95))
            t0 = time.perf_counter()
            writer(sol)
            times[i] = time.perf_counter() - t0
    finally:
        writer.close()
    assert len(xec_nlp.load_profiles(folder)) == points
    return times


def npz_rewrite(folder, count, n, repeats=3):
    profiles = {f"p{i}": np.zeros((n + 1, 2)) for i in range(count)}
    path = os.path.join(folder, "profiles.npz")
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        np.savez(path + ".tmp.npz", **profiles)
        os.replace(path + ".tmp.npz", path)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=10000)
    ap.add_argument("--n", type=int, default=200)
    args = ap.parse_args()
    sizes = [s for s in (10, 1000, 10000) if s <= args.points]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        times = store_timings(os.path.join(tmp, "store"), args.points, args.n)
        total = time.perf_counter() - t0
        old = {s: npz_rewrite(tmp, s, args.n) for s in sizes}
    print("| points written | store: ms per point (CSV row + profile, fsync'd) | "
          "old npz rewrite: ms per point | ratio |")
    print("|---|---|---|---|")
    for s in sizes:
        new = 1e3 * float(np.median(times[s - 10:s]))
        print(f"| {s} | {new:.3f} | {1e3 * old[s]:.1f} | {1e3 * old[s] / new:.0f}x |")
    print(f"\n{args.points} points written in {total:.2f} s "
          f"(first 100: {1e3 * times[:100].mean():.3f} ms/point, "
          f"last 100: {1e3 * times[-100:].mean():.3f} ms/point)")


if __name__ == "__main__":
    main()
