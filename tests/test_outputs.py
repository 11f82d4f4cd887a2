"""Nothing lost, nothing wrong: outputs torn at random offsets, two writers on one folder,
resumes with other options, Ctrl-C.  After each: the exact result of an uninterrupted
run, or a refusal naming the file (exit 2), never a silently wrong row or profile."""
import csv
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import xec_nlp
from xec_nlp.cli import sweep_main
from xec_nlp.records import FolderBusy, FolderLock, OutputError, Table

ARGS = ["--nk", "6", "--kmin", "0.5", "--kmax", "20", "--n", "40", "--model", "xec",
        "--no-figures", "--quiet"]
NUMBERS = ("k", "w", "b", "h", "R", "a", "contact_radius", "foot_volume", "energy")


def rows(folder):
    with open(os.path.join(folder, "sweep.csv"), newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "full"
    assert sweep_main(ARGS + ["--out", str(out)]) == 0
    return out


def same_as(baseline, folder):
    """The folder's sweep equals the uninterrupted one: the same points once each, the
    same solutions (to the solver's tolerance: a resumed walk starts elsewhere), each
    stored profile its row's."""
    want = {float(r["k"]): r for r in rows(baseline)}
    got = rows(folder)
    assert sorted(float(r["k"]) for r in got) == sorted(want)
    for r in got:
        ref = want[float(r["k"])]
        for name in NUMBERS:
            assert float(r[name]) == pytest.approx(float(ref[name]), rel=1e-7, abs=1e-9), name
    profiles = xec_nlp.load_profiles(folder)
    reference = xec_nlp.load_profiles(baseline)
    assert set(profiles) == set(reference)
    for key, prof in profiles.items():
        assert np.all(np.isfinite(prof)) and prof.shape == reference[key].shape
        assert np.allclose(prof, reference[key], atol=1e-6), key


def copy(baseline, tmp_path, name="run"):
    out = tmp_path / name
    shutil.copytree(baseline, out)
    return out


def torn(path, rng, within_last=1):
    """Cut a file at a random byte inside its last ``within_last`` lines (not at a line end)."""
    data = open(path, "rb").read()
    ends = [i for i, b in enumerate(data) if b == ord("\n")]
    start = ends[-1 - within_last] + 1
    cut = int(rng.integers(start + 1, ends[-1]))      # strictly inside a line
    with open(path, "r+b") as fh:
        fh.truncate(cut)
    return data[:cut]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_torn_last_row_is_dropped_and_redone(baseline, tmp_path, seed):
    out = copy(baseline, tmp_path)
    torn(out / "sweep.csv", np.random.default_rng(seed))
    assert sweep_main(ARGS + ["--out", str(out), "--resume"]) == 0
    same_as(baseline, out)


@pytest.mark.parametrize("seed", [3, 4])
def test_a_crash_while_indexing_a_profile_resumes_exactly(baseline, tmp_path, seed):
    """Killed while the last point's index row was written: that point's CSV row is not
    there either (the row comes last); the half index row and the profile go."""
    out = copy(baseline, tmp_path)
    torn(out / "profiles_index.csv", np.random.default_rng(seed))
    lines = open(out / "sweep.csv").read().splitlines(keepends=True)
    open(out / "sweep.csv", "w").write("".join(lines[:-1]))
    assert sweep_main(ARGS + ["--out", str(out), "--resume"]) == 0
    same_as(baseline, out)


def test_a_profile_written_but_not_indexed_is_cut_off(baseline, tmp_path):
    out = copy(baseline, tmp_path)
    with open(out / "profiles.f8", "ab") as fh:     # a profile half written, not indexed
        fh.write(np.arange(37.0).tobytes())
    assert sweep_main(ARGS + ["--out", str(out), "--resume"]) == 0
    same_as(baseline, out)


@pytest.mark.parametrize("damage", ["data short", "data gone", "index empty", "index gone",
                                    "index row lost"])
def test_what_a_crash_or_a_full_disk_leaves_is_repaired(baseline, tmp_path, capsys, damage):
    """A data file shorter than its index (a full disk, a copy cut short), a lost or
    empty index, an index that lost its last row: the points whose profiles were lost
    are solved again (they used to be refused)."""
    out = copy(baseline, tmp_path)
    if damage == "data short":
        with open(out / "profiles.f8", "r+b") as fh:
            fh.truncate(os.path.getsize(out / "profiles.f8") - 800)
    elif damage == "data gone":
        os.remove(out / "profiles.f8")
    elif damage == "index empty":
        open(out / "profiles_index.csv", "w").close()
    elif damage == "index gone":
        os.remove(out / "profiles_index.csv")
    elif damage == "index row lost":
        lines = open(out / "profiles_index.csv").read().splitlines(keepends=True)
        open(out / "profiles_index.csv", "w").write("".join(lines[:-1]))
    assert sweep_main(ARGS + ["--out", str(out), "--resume"]) == 0
    assert "--resume repaired" in capsys.readouterr().err
    same_as(baseline, out)
    assert len(xec_nlp.store.read_index(out)["key"]) == len(rows(out))


@pytest.mark.parametrize("damage, words", [
    ("middle row", "line 3"),
    ("header", "other columns"),
    ("not text", "not UTF-8"),
    ("index middle row", "profiles_index.csv, line 3"),
])
def test_damage_no_crash_leaves_is_refused_naming_the_file(baseline, tmp_path, capsys,
                                                          damage, words):
    out = copy(baseline, tmp_path)
    if damage == "middle row":
        lines = open(out / "sweep.csv").read().splitlines(keepends=True)
        lines[2] = lines[2][: len(lines[2]) // 2] + "\n"
        open(out / "sweep.csv", "w").write("".join(lines))
    elif damage == "header":
        text = open(out / "sweep.csv").read()
        open(out / "sweep.csv", "w").write(text.replace("contact_radius", "contact", 1))
    elif damage == "not text":
        data = open(out / "sweep.csv", "rb").read()
        open(out / "sweep.csv", "wb").write(data[:300] + b"\x80\x81" + data[302:])
    elif damage == "index middle row":
        lines = open(out / "profiles_index.csv").read().splitlines(keepends=True)
        lines[2] = lines[2][: len(lines[2]) // 2] + "\n"
        open(out / "profiles_index.csv", "w").write("".join(lines))
    kept = {name: open(out / name, "rb").read() for name in
            ("sweep.csv", "profiles.f8", "profiles_index.csv")}
    assert sweep_main(ARGS + ["--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "xec-sweep:" in err and len(err.splitlines()) == 1, err
    for name, data in kept.items():                # a refusal writes nothing
        assert open(out / name, "rb").read() == data, name


def test_an_empty_csv_left_by_a_kill_before_the_header(tmp_path, baseline):
    out = tmp_path / "fresh"
    out.mkdir()
    open(out / "sweep.csv", "w").close()
    assert sweep_main(ARGS + ["--out", str(out), "--resume"]) == 0
    same_as(baseline, out)


@pytest.mark.parametrize("option, value", [("--n", "41"), ("--elastic", "sneddon"),
                                           ("--method", "meniscus")])
def test_resume_with_other_options_is_refused(baseline, tmp_path, capsys, option, value):
    out = copy(baseline, tmp_path)
    args = list(ARGS)
    if option in args:
        args[args.index(option) + 1] = value
    else:
        args += [option, value]
    assert sweep_main(args + ["--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "other options" in err or option in err
    same_as(baseline, out)                        # nothing was changed


def test_output_paths_that_cannot_be_used_are_refused(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    folder_csv = tmp_path / "csv_is_folder"
    (folder_csv / "sweep.csv").mkdir(parents=True)
    locked = tmp_path / "ro"
    locked.mkdir()
    os.chmod(locked, 0o500)
    cases = [(str(a_file), "is a file"), ("", "is empty"),
             (str(folder_csv), "is a folder, not a CSV file")]
    if os.geteuid() != 0:                         # root writes anywhere
        cases.append((str(locked / "sub"), "cannot be written"))
    for out, words in cases:
        assert sweep_main(ARGS + ["--out", out]) == 2, out
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err, (out, err)


def test_a_folder_lock_is_exclusive_and_says_who_holds_it(tmp_path):
    with FolderLock(tmp_path, "xec-sweep"):
        with pytest.raises(FolderBusy, match=f"pid {os.getpid()}"):
            FolderLock(tmp_path, "xec-sweep")
    FolderLock(tmp_path, "again").release()       # released: free again


def _start_sweep(out, extra=()):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.Popen([sys.executable, "-m", "xec_nlp.cli.sweep", "--nk", "40", "--n", "200",
                             "--model", "xec", "--no-figures", "--out", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _wait_for_rows(out, count, proc, timeout=120):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if (out / "sweep.csv").exists() and len(open(out / "sweep.csv").readlines()) > count:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError("the sweep wrote no rows")


def test_two_sweeps_on_one_folder_the_second_is_refused(tmp_path, capsys):
    out = tmp_path / "shared"
    first = _start_sweep(out)
    try:
        _wait_for_rows(out, 2, first)
        assert sweep_main(ARGS + ["--out", str(out), "--resume"]) == 2
        assert "in use by pid" in capsys.readouterr().err
        assert sweep_main(ARGS + ["--out", str(out)]) == 2
    finally:
        stdout, stderr = first.communicate(timeout=300)
    assert first.returncode == 0, stderr
    got = rows(out)
    keys = [float(r["k"]) for r in got]
    assert len(got) == 40 and len(set(keys)) == 40
    assert len(xec_nlp.load_profiles(out)) == 40


def test_ctrl_c_stops_between_points_with_exit_130_and_resume_completes(tmp_path):
    out = tmp_path / "interrupted"
    proc = _start_sweep(out)
    _wait_for_rows(out, 4, proc)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "SystemError" not in stderr
    assert "stopped by Ctrl-C" in stderr
    first = rows(out)
    assert 4 <= len(first) < 40
    table = Table(out / "sweep.csv", list(first[0]), resume=True)   # whole rows only
    assert table.dropped == 0 and len(table.rows) == len(first)
    table.close()
    again = _start_sweep(out, ["--resume"])
    stdout, stderr = again.communicate(timeout=300)
    assert again.returncode == 0, stderr
    got = rows(out)
    assert len(got) == 40 and len({float(r["k"]) for r in got}) == 40
    profiles = xec_nlp.load_profiles(out)
    assert len(profiles) == 40
    for r in got:                                 # each stored profile is its row's solution
        key = xec_nlp.store.profile_key("xec", *(float(r[x]) for x in ("k", "w", "s", "b")))
        assert profiles[key][-1, 1] == pytest.approx(float(r["h"]), rel=1e-12)


def test_table_writes_one_line_per_row_and_drops_only_a_torn_tail(tmp_path):
    path = tmp_path / "t.csv"
    with Table(path, ("a", "note")) as t:
        t.append({"a": np.float64(0.5), "note": "two\nlines"})
        t.append({"a": 2, "note": "ok"})
    text = path.read_text()
    assert text == "a,note\n0.5,two / lines\n2,ok\n"
    with open(path, "a") as fh:
        fh.write("3,half")
    t = Table(path, ("a", "note"), resume=True)
    assert t.dropped == 1 and [r["a"] for r in t.rows] == ["0.5", "2"]
    t.close()
    assert path.read_text() == "a,note\n0.5,two / lines\n2,ok\n"
    with pytest.raises(OutputError, match="other columns"):
        Table(path, ("a", "b"), resume=True)


# --- xec-fit: the batch table, paths, overlays, two runs, Ctrl-C, workers ---------------

@pytest.fixture(scope="module")
def edges(tmp_path_factory):
    """Four edge files (and a small library) of known spheres, in two folders."""
    from xec_nlp.measure.fit import library as lib_mod
    from xec_nlp.testing import synthetic as syn
    root = tmp_path_factory.mktemp("edges")
    lib = lib_mod.build_library(np.geomspace(1, 30, 6), [1.7, 1.8, 1.9], n=60)
    lib.save(root / "lib.npz")
    model = xec_nlp.XECModel(n=60)
    paths = []
    for i, (k, w, folder) in enumerate([(3.0, 1.8, "a"), (6.0, 1.85, "a"), (10.0, 1.8, "b"),
                                         (4.0, 1.75, "b")]):
        sol = model.solve(k, w, b=lib.b_over_k * k)
        x, z = syn.synthetic_edge(sol.profile, R0=25.0, noise=0.003, rng=i)
        (root / folder).mkdir(exist_ok=True)
        path = root / folder / ("e.csv" if i in (0, 2) else f"e{i}.csv")
        with open(path, "w", newline="") as fh:
            csv.writer(fh).writerows([("x", "z")] + list(zip(x, z)))
        paths.append(str(path))
    return root, paths


def fit_rows(out):
    with open(out / "fits.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_batch_fit_resumes_from_an_empty_or_torn_table(edges, tmp_path):
    from xec_nlp.cli import fit_main
    root, paths = edges
    out = tmp_path / "fit"
    args = paths + ["--library", str(root / "lib.npz"), "--out", str(out)]
    out.mkdir()
    open(out / "fits.csv", "w").close()           # killed before its header
    assert fit_main(args + ["--resume"]) == 0
    first = fit_rows(out)
    assert len(first) == 4
    torn(out / "fits.csv", np.random.default_rng(7))
    assert fit_main(args + ["--resume"]) == 0
    again = fit_rows(out)
    assert [r["file"] for r in again] == [r["file"] for r in first]
    for a, b in zip(again, first):
        assert float(a["k"]) == pytest.approx(float(b["k"]), rel=1e-6)
    assert fit_main(args + ["--resume"]) == 0      # nothing left to do, nothing added
    assert len(fit_rows(out)) == 4


def test_one_file_under_two_spellings_is_fitted_once_and_overlays_do_not_collide(
        edges, tmp_path, monkeypatch):
    from xec_nlp.cli import fit_main
    root, paths = edges
    monkeypatch.chdir(root / "a")
    out = tmp_path / "fit"
    assert fit_main(["./e.csv", paths[0], paths[2], "--library", str(root / "lib.npz"),
                     "--out", str(out)]) == 0
    assert len(fit_rows(out)) == 2                # a/e.csv once, b/e.csv once
    overlays = sorted(p.name for p in out.glob("*_fit.png"))
    assert len(overlays) == 2 and len(set(overlays)) == 2, overlays
    assert fit_main([paths[0], "--library", str(root / "lib.npz"), "--out", str(out),
                     "--resume"]) == 0             # done under the other spelling
    assert len(fit_rows(out)) == 2


def test_a_second_batch_on_one_folder_is_refused(edges, tmp_path, capsys):
    from xec_nlp.cli import fit_main
    root, paths = edges
    out = tmp_path / "busy"
    out.mkdir()
    with FolderLock(out, "xec-fit"):
        assert fit_main(paths[:1] + ["--library", str(root / "lib.npz"), "--out", str(out)]) == 2
    assert "in use by pid" in capsys.readouterr().err
    assert not (out / "fits.csv").exists()


def test_bad_files_are_one_line_error_rows_and_the_batch_goes_on(edges, tmp_path):
    from xec_nlp.cli import fit_main
    root, paths = edges
    empty = tmp_path / "empty.png"
    empty.write_bytes(b"")
    text = tmp_path / "text.png"
    text.write_text("not an image\n" * 3)
    huge = tmp_path / "huge.csv"
    with open(huge, "w", newline="") as fh:
        x, z = np.loadtxt(paths[0], delimiter=",", skiprows=1).T
        csv.writer(fh).writerows([("x", "z")] + list(zip(x * 1e150, z * 1e150)))
    out = tmp_path / "bad"
    assert fit_main([str(empty), str(text), str(huge), paths[1], "--library",
                     str(root / "lib.npz"), "--pixel-size", "0.2", "--out", str(out)]) == 1
    lines = open(out / "fits.csv").read().splitlines()
    assert len(lines) == 5                        # header + one line per file
    got = {os.path.basename(r["file"]): r for r in fit_rows(out)}
    assert got["empty.png"]["message"].startswith("error: cannot read")
    assert got["text.png"]["message"].startswith("error: cannot read")
    assert got["e1.csv"]["success"] == "True"


@pytest.mark.parametrize("library, words", [("garbage", "is not a profile library"),
                                            ("csv", "is not a profile library")])
def test_a_library_that_is_not_one_is_a_usage_error(edges, tmp_path, capsys, library, words):
    from xec_nlp.cli import fit_main
    root, paths = edges
    path = tmp_path / ("lib.npz" if library == "garbage" else "lib.csv")
    path.write_bytes(os.urandom(300) if library == "garbage" else b"x,z\n1,2\n")
    with pytest.raises(SystemExit) as exc:
        fit_main(paths[:1] + ["--library", str(path), "--out", str(tmp_path / "o")])
    assert exc.value.code == 2 and words in capsys.readouterr().err


def test_a_malformed_dask_address_is_a_usage_error(edges, tmp_path, capsys):
    pytest.importorskip("distributed")
    from xec_nlp.cli import fit_main
    root, paths = edges
    t0 = time.time()
    with pytest.raises(SystemExit) as exc:
        fit_main(paths[:1] + ["--library", str(root / "lib.npz"), "--dask", "no-such-host:notaport",
                              "--out", str(tmp_path / "o")])
    assert exc.value.code == 2 and "--dask" in capsys.readouterr().err
    assert time.time() - t0 < 30


def _workers_of(marker):
    done = subprocess.run(["pgrep", "-f", marker], capture_output=True, text=True)
    return [int(p) for p in done.stdout.split()]


@pytest.mark.parametrize("how", ["SIGINT", "SIGKILL"])
def test_a_stopped_batch_leaves_no_worker_behind(edges, tmp_path, how):
    root, paths = edges
    out = tmp_path / f"stopped_{how}"                   # the marker pgrep looks for
    many = paths * 1
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "xec_nlp.cli.fit", *many, "--library",
                             str(root / "lib.npz"), "--workers", "2", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    t0 = time.time()
    while len(_workers_of(str(out))) < 3 and time.time() - t0 < 60:   # parent + 2 workers
        time.sleep(0.05)
    assert len(_workers_of(str(out))) >= 3, proc.communicate()
    proc.send_signal(signal.SIGINT if how == "SIGINT" else signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=60)
    if how == "SIGINT":
        assert proc.returncode in (130, 0), stderr      # 0: it had finished already
        assert "Traceback" not in stderr
        if proc.returncode == 130:
            assert len(open(out / "fits.csv").read().splitlines()) >= 1
    t0 = time.time()
    while _workers_of(str(out)) and time.time() - t0 < 10:
        time.sleep(0.1)
    assert not _workers_of(str(out)), "workers outlived their parent"
