"""``xec-sweep --resume`` after any crash: the three output files cut at random bytes
(alone and together), the run killed (SIGKILL) after random delays, Ctrl-C.  After
each, the resumed folder must hold exactly what an uninterrupted run writes: the same
points once each, the same values (to the solver's tolerance: a resumed walk starts
elsewhere), every profile loadable and its row's.  Options that differ from the run's
are refused in one line, and a refusal changes nothing.

One reference sweep per module (a small grid that the auto method solves on the
profile below k = 30 and on the meniscus above); cuts are resumed in-process, kills
run the real command in a subprocess."""
import csv
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import xec_nlp
from xec_nlp.cli.sweep import main as sweep_main
from xec_nlp.records import Table
from xec_nlp.store import read_index

GRID = ["--kmin", "0.5", "--kmax", "50", "--nk", "6", "--n", "40", "--no-figures", "--quiet"]
FILES = ("profiles.f8", "profiles_index.csv", "sweep.csv")
NUMBERS = ("k", "w", "b", "n", "h", "R", "a", "contact_radius", "foot_volume", "hertz", "bulk",
           "surface", "adhesion", "energy", "laplace_pressure")
SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                      HealthCheck.too_slow])


def command(*args):
    """The argv of ``xec-sweep args`` (the console script's entry point, in this Python)."""
    return [sys.executable, "-m", "xec_nlp.cli.sweep", *map(str, args)]


def rows(folder):
    with open(os.path.join(folder, "sweep.csv"), newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of GRID (the real command), and its wall time [s]."""
    out = tmp_path_factory.mktemp("reference") / "full"
    t0 = time.perf_counter()
    done = subprocess.run(command(*GRID, "--out", out), capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    assert done.returncode == 0, done.stderr
    got = rows(out)
    assert len(got) == 12 and {r["model"] for r in got} == {"xec", "tea"}
    methods = {r["method"] for r in got if r["model"] == "xec"}
    assert methods == {"profile", "meniscus"}, methods      # both transcriptions occur
    assert {r["n"] for r in got if r["method"] == "meniscus"} == {"25"}   # max(25, 40 // 4)
    return out, seconds


def same_as(reference, folder):
    """``folder`` holds what the uninterrupted run wrote (see the module docs)."""
    want = {(r["model"], float(r["k"])): r for r in rows(reference)}
    got = rows(folder)
    points = [(r["model"], float(r["k"])) for r in got]
    assert sorted(points) == sorted(want), "another set of points (or one twice)"
    for r in got:
        ref = want[(r["model"], float(r["k"]))]
        for name in NUMBERS:
            assert float(r[name]) == pytest.approx(float(ref[name]), rel=1e-7, abs=1e-9), name
        for name in ("method", "option_n", "option_method", "elastic", "success"):
            assert r[name] == ref[name], name
    profiles = xec_nlp.load_profiles(folder)
    expected = xec_nlp.load_profiles(reference)
    assert set(profiles) == set(expected)
    assert len(read_index(folder)["key"]) == len(got), "profiles without their row were kept"
    for key, prof in profiles.items():
        assert prof.shape == expected[key].shape and np.all(np.isfinite(prof)), key
        assert np.allclose(prof, expected[key], rtol=0, atol=1e-6), key
    for r in got:                              # each profile is its own row's solution
        key = xec_nlp.store.profile_key(r["model"], *(float(r[x]) for x in "kwsb"))
        assert profiles[key][-1, 1] == pytest.approx(float(r["h"]), rel=1e-12), key


def fresh_copy(reference):
    folder = tempfile.mkdtemp(prefix="resume_")
    out = os.path.join(folder, "run")
    shutil.copytree(reference, out)
    return folder, out


def cut(path, fraction):
    """Keep the first ``fraction`` of a file's bytes (``None``: leave it whole)."""
    if fraction is None:
        return
    size = os.path.getsize(path)
    with open(path, "r+b") as fh:
        fh.truncate(int(round(fraction * size)))


def resume(out):
    """``xec-sweep GRID --out out --resume``, in this process; its exit status."""
    return sweep_main(GRID + ["--out", str(out), "--resume"])


# --- files cut at any byte ---------------------------------------------------------

fraction = st.one_of(st.none(), st.floats(0.0, 1.0))


@settings(max_examples=12, **SETTINGS)
@given(cuts=st.tuples(fraction, fraction, fraction))
def test_any_cut_of_the_three_files_resumes_to_the_uninterrupted_run(reference, cuts):
    """Each of profiles.f8, profiles_index.csv, sweep.csv kept whole or cut at any byte
    (a crash cuts the one being written; a copy, a full disk or a machine's crash can
    cut any), then --resume."""
    folder, out = fresh_copy(reference[0])
    try:
        for name, at in zip(FILES, cuts):
            cut(os.path.join(out, name), at)
        assert resume(out) == 0
        same_as(reference[0], out)
    finally:
        shutil.rmtree(folder)


@settings(max_examples=10, **SETTINGS)
@given(point=st.integers(0, 11), stage=st.sampled_from(FILES), at=st.floats(0.0, 1.0))
def test_a_kill_at_any_byte_of_any_append_resumes_exactly(reference, point, stage, at):
    """The writer's own crash states: the first ``point`` points whole, then point
    ``point + 1``'s profile, index row or CSV row (in that order) cut at any byte."""
    folder, out = fresh_copy(reference[0])
    try:
        index = read_index(out)
        offsets = list(index["offset"]) + [os.path.getsize(os.path.join(out, FILES[0])) // 8]
        lines = {name: open(os.path.join(out, name), "rb").read().split(b"\n")[:-1]
                 for name in FILES[1:]}

        def upto(name, count, partial=b""):     # header + ``count`` rows (+ a torn one)
            body = b"".join(line + b"\n" for line in lines[name][:1 + count])
            with open(os.path.join(out, name), "wb") as fh:
                fh.write(body + partial)

        def part(line):
            return (line + b"\n")[:int(at * len(line))]      # never its line end
        start, stop = offsets[point] * 8, offsets[point + 1] * 8
        with open(os.path.join(out, FILES[0]), "r+b") as fh:
            fh.truncate(stop if stage != FILES[0] else start + int(at * (stop - start)))
        upto(FILES[1], point, part(lines[FILES[1]][1 + point]) if stage == FILES[1] else b"")
        if stage == FILES[2]:
            upto(FILES[1], point + 1)
        upto(FILES[2], point, part(lines[FILES[2]][1 + point]) if stage == FILES[2] else b"")
        assert resume(out) == 0
        same_as(reference[0], out)
    finally:
        shutil.rmtree(folder)


# --- the real command killed ------------------------------------------------------

def _kill_after(out, delay, resume_flag):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(command(*GRID, "--out", out, *(["--resume"] if resume_flag else [])),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    try:
        proc.wait(timeout=delay)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGKILL)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode in (0, -signal.SIGKILL), stderr.decode()
    return proc.returncode


@settings(max_examples=4, **SETTINGS)
@given(delays=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=3))
def test_sigkill_at_random_times_then_resume_is_the_uninterrupted_run(reference, delays):
    """The sweep killed with SIGKILL after random delays (each later run a --resume, killed
    too), then --resume to the end."""
    folder = tempfile.mkdtemp(prefix="killed_")
    out = os.path.join(folder, "run")
    try:
        for i, d in enumerate(delays):
            _kill_after(out, d * reference[1], resume_flag=i > 0)
        assert resume(out) == 0
        same_as(reference[0], out)
    finally:
        shutil.rmtree(folder)


def test_three_sigkills_then_resume(reference, tmp_path):
    """The issue's case: killed three times while it writes, then --resume."""
    out = tmp_path / "run"
    for i in range(3):
        env = {**os.environ, "MPLBACKEND": "Agg"}
        proc = subprocess.Popen(command(*GRID, "--out", out, *(["--resume"] if i else [])),
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        before = len(rows(out)) if (out / "sweep.csv").exists() else 0
        t0 = time.time()
        while time.time() - t0 < 60 and proc.poll() is None:      # kill after a new row
            if (out / "sweep.csv").exists() and len(rows(out)) > before:
                break
            time.sleep(0.005)
        proc.kill()
        proc.wait()
    assert len(rows(out)) < 12, "the kills came too late to test anything"
    assert resume(out) == 0
    same_as(reference[0], out)


def test_ctrl_c_exits_130_leaves_whole_files_and_resumes(reference, tmp_path):
    out = tmp_path / "run"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(command(*GRID, "--out", out), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, env=env)
    t0 = time.time()
    while not ((out / "sweep.csv").exists() and len(rows(out)) >= 1):
        assert proc.poll() is None and time.time() - t0 < 60, proc.communicate()
        time.sleep(0.005)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "stopped by Ctrl-C" in stderr
    first = rows(out)
    assert 1 <= len(first) < 12
    for name in FILES[1:]:                    # whole rows only, and one profile per row
        assert open(out / name, "rb").read().endswith(b"\n"), name
        table = Table(out / name, list(csv.reader(open(out / name)))[0], resume=True)
        table.close()
        assert table.dropped == 0 and len(table.rows) == len(first), name
    assert len(xec_nlp.load_profiles(out)) == len(first)
    assert resume(out) == 0
    same_as(reference[0], out)


# --- what a resume must refuse, and the cases the issue names ----------------------

@pytest.mark.parametrize("damage", ["torn row", "empty index", "half data", "no index",
                                    "no data", "no sweep.csv"])
def test_the_issues_damages_are_repaired(reference, tmp_path, damage, capsys):
    out = tmp_path / "run"
    shutil.copytree(reference[0], out)
    if damage == "torn row":
        data = open(out / "sweep.csv", "rb").read()
        with open(out / "sweep.csv", "wb") as fh:
            fh.write(data[:len(data) - 40])
    elif damage == "empty index":
        open(out / "profiles_index.csv", "w").close()
    elif damage == "half data":
        cut(out / "profiles.f8", 0.5)
        with pytest.raises(xec_nlp.records.OutputError, match="truncated"):
            xec_nlp.load_profiles(out)      # unreadable before the repair, readable after
    else:
        os.remove(out / {"no index": "profiles_index.csv", "no data": "profiles.f8",
                         "no sweep.csv": "sweep.csv"}[damage])
    assert resume(out) == 0
    assert "--resume repaired" in capsys.readouterr().err
    same_as(reference[0], out)


@pytest.mark.parametrize("option, value, words", [
    ("--n", "41", "--n 40 there, 41 now"),
    ("--elastic", "sneddon", "--elastic 'hertz' there, 'sneddon' now"),
    ("--method", "profile", "--method 'auto' there, 'profile' now"),
    ("--kmax", "20", "k values"),
    ("--w", "1.9", "w values [1.95] there, [1.9] now"),
    ("--model", "xec", "--model"),
])
def test_other_options_are_refused_in_one_line_and_change_nothing(reference, tmp_path, capsys,
                                                                 option, value, words):
    out = tmp_path / "run"
    shutil.copytree(reference[0], out)
    cut(out / "sweep.csv", 0.7)                # even with a repair to do
    before = {name: open(out / name, "rb").read() for name in FILES + ("run.json",)}
    args = list(GRID)
    if option in args:
        args[args.index(option) + 1] = value
    else:
        args += [option, value]
    assert sweep_main(args + ["--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err and "other options" in err, err
    assert {name: open(out / name, "rb").read() for name in before} == before


def test_other_options_are_refused_by_the_rows_without_a_manifest(reference, tmp_path, capsys):
    """run.json lost: each row's own options (--n asked, --method) and point still say
    whether it belongs to this run; the same options resume and write run.json anew."""
    out = tmp_path / "run"
    shutil.copytree(reference[0], out)
    os.remove(out / "run.json")
    args = list(GRID)
    args[args.index("--n") + 1] = "80"
    assert sweep_main(args + ["--out", str(out), "--resume"]) == 2
    assert "line 2, holds a point of a run with --n 40" in capsys.readouterr().err
    args = list(GRID)
    args[args.index("--kmax") + 1] = "60"
    assert sweep_main(args + ["--out", str(out), "--resume"]) == 2
    assert "does not have" in capsys.readouterr().err
    assert not (out / "run.json").exists()
    assert resume(out) == 0 and (out / "run.json").exists()
    same_as(reference[0], out)


@pytest.mark.parametrize("damage, words", [
    ("csv header", "other columns"),
    ("csv not utf-8", "not UTF-8"),
    ("csv middle row", "line 3"),
    ("index header", "other columns"),
    ("index offsets", "not written by ProfileStore"),
    ("rows of other points", "not one run's records"),
    ("torn header of another file", "not a CSV table written by xec_nlp"),
])
def test_files_no_crash_can_leave_are_refused(reference, tmp_path, capsys, damage, words):
    out = tmp_path / "run"
    shutil.copytree(reference[0], out)
    csv_lines = open(out / "sweep.csv", "rb").read().split(b"\n")
    index_lines = open(out / "profiles_index.csv", "rb").read().split(b"\n")
    if damage == "csv header":
        csv_lines[0] = csv_lines[0].replace(b"energy", b"U", 1)
    elif damage == "csv not utf-8":
        csv_lines[3] = csv_lines[3].replace(b"xec", b"\xff\xfe", 1)
    elif damage == "csv middle row":
        csv_lines[2] = csv_lines[2][:len(csv_lines[2]) // 2]
    elif damage == "index header":
        index_lines[0] = b"key,offset,rows"
    elif damage == "index offsets":
        cells = index_lines[3].split(b",")
        cells[-2] = b"7"
        index_lines[3] = b",".join(cells)
    elif damage == "rows of other points":
        csv_lines[2], csv_lines[3] = csv_lines[3], csv_lines[2]
    elif damage == "torn header of another file":
        csv_lines = [b"time,value"]               # no line end: read as a torn header
    open(out / "sweep.csv", "wb").write(b"\n".join(csv_lines))
    open(out / "profiles_index.csv", "wb").write(b"\n".join(index_lines))
    before = {name: open(out / name, "rb").read() for name in FILES}
    assert resume(out) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err and "xec-sweep:" in err, err
    assert {name: open(out / name, "rb").read() for name in FILES} == before


def test_a_full_disk_is_one_line_and_resume_completes(reference, tmp_path, monkeypatch, capsys):
    """The disk fills while a profile is written (half of it reaches the file): exit 2,
    one line naming the file; once there is room, --resume completes the run."""
    import errno

    from xec_nlp.store import ProfileStore
    real, calls = ProfileStore.append, []

    def filling(self, model, k, w, s, b, profile):
        calls.append(k)
        if len(calls) == 5:
            data = np.ascontiguousarray(profile, dtype="<f8").tobytes()
            self._data.write(data[:len(data) // 2])
            self._data.flush()
            raise OSError(errno.ENOSPC, "No space left on device",
                          os.path.join(self.folder, "profiles.f8"))
        return real(self, model, k, w, s, b, profile)
    monkeypatch.setattr(ProfileStore, "append", filling)
    out = tmp_path / "run"
    assert sweep_main(GRID + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "profiles.f8: No space left on device" in err[-1] and "--resume" in err[-1], err
    assert "Traceback" not in "\n".join(err) and len(rows(out)) == 4
    monkeypatch.setattr(ProfileStore, "append", real)
    assert resume(out) == 0
    same_as(reference[0], out)
