"""The commands as users run them (subprocesses): SI in and out, one-line errors with
exit status 2, xec-solve's table and JSON, sweeps in w and 2-D grids, the profile store."""
import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import xec_nlp
from xec_nlp.model.solution import ROW_FIELDS, SI_FIELDS
from xec_nlp.cli.sweep import sweep_fields
from xec_nlp.store import ProfileStore, load_profiles, read_index


def run(command, *args):
    """``python -m xec_nlp.cli.<command> args``: what the console script runs."""
    return subprocess.run([sys.executable, "-m", f"xec_nlp.cli.{command}", *map(str, args)],
                          capture_output=True, text=True)


def read_rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("R0, gamma, W, K_range", [
    (20e-6, 0.02, 0.039, (100, 1e5)),        # the example (it used to die: w = 50)
    (5e-6, 0.09, 0.178, (10, 1e6)),          # small, stiff surface tension, W near 2 gamma
    (100e-6, 0.02, 0.01, (10, 1e6)),         # large sphere, weak adhesion
])
def test_si_sweep_columns_agree_with_params_and_solution(tmp_path, R0, gamma, W, K_range):
    out = tmp_path / "out"
    done = run("sweep", "--R0", R0, "--gamma", gamma, "--W", W, "--K-range", *K_range,
               "--nk", 3, "--model", "xec", "--n", 60, "--no-figures", "--quiet", "--out", out)
    assert done.returncode == 0, done.stderr
    rows = read_rows(out / "sweep.csv")
    assert tuple(rows[0]) == sweep_fields(si=True) and len(rows) == 3
    header = tuple(rows[0])
    assert header[:len(ROW_FIELDS)] == ROW_FIELDS and header[-len(SI_FIELDS):] == SI_FIELDS
    Ks = sorted(float(r["K_Pa"]) for r in rows)
    assert Ks[0] == pytest.approx(K_range[0], rel=1e-12) and Ks[-1] == pytest.approx(K_range[1], rel=1e-12)
    for r in rows:
        K = float(r["K_Pa"])
        p = xec_nlp.Params.from_physical(R0=R0, gamma=gamma, W=W, K=K)
        assert float(r["k"]) == pytest.approx(p.k, rel=1e-12)
        assert float(r["w"]) == pytest.approx(p.w, rel=1e-12)
        assert float(r["b"]) == pytest.approx(p.b, rel=1e-12)
        assert float(r["W_N_per_m"]) == pytest.approx(W, rel=1e-12)
        assert float(r["B_Pa"]) == pytest.approx(3 * K, rel=1e-12)
        units = xec_nlp.Units(R0=R0, gamma=gamma)   # the row's own values, in SI
        for name, scale in (("h", units.length), ("R", units.length), ("a", units.length),
                            ("contact_radius", units.length), ("foot_volume", units.volume),
                            ("energy", units.energy), ("hertz", units.energy),
                            ("adhesion", units.energy), ("laplace_pressure", units.pressure)):
            col = next(c for c in SI_FIELDS if c.startswith(name + "_") and c.count("_") ==
                       name.count("_") + 1)
            assert float(r[col]) == pytest.approx(float(r[name]) * scale, rel=1e-12), col
        # and an independent solve through the API (cold, not continued: solver tolerance)
        phys = xec_nlp.solve_xec(p.k, p.w, n=60).to_physical(R0, gamma)
        for col, name in (("h_m", "h"), ("contact_radius_m", "contact_radius"),
                          ("foot_volume_m3", "foot_volume"), ("energy_J", "energy"),
                          ("laplace_pressure_Pa", "laplace_pressure")):
            assert float(r[col]) == pytest.approx(phys[name], rel=1e-4), col


BAD = [
    ("sweep", ["--R0", "-1", "--gamma", "0.02"], "--R0"),
    ("sweep", ["--R0", "2e-5", "--gamma", "0.02", "--W", "0.05"], "--W"),
    ("sweep", ["--R0", "2e-5", "--gamma", "0.02", "--K-range", "1e5", "100"], "--K-range"),
    ("sweep", ["--gamma", "0.02", "--W", "0.01"], "--R0"),
    ("sweep", ["--kmin", "5", "--kmax", "1"], "--kmax"),
    ("sweep", ["--nk", "0"], "--nk"),
    ("sweep", ["--n", "4"], "--n"),
    ("sweep", ["--vary", "w"], "--k"),
    ("sweep", ["--vary", "q"], "--vary"),
    ("sweep", ["--nu", "0.7"], "nu"),
    ("sweep", ["--b", "-1"], "--b"),
    ("sweep", ["--vary", "b", "--k", "2", "--b", "0.5", "inf"], "--b inf"),   # was a traceback
    ("sweep", ["--k", "1", "--K", "100", "--R0", "1e-5", "--gamma", "0.02"], "--K"),
    ("sweep", ["--kmin", "abc"], "--kmin"),
    ("solve", [], "--k"),
    ("solve", ["--k", "-1"], "--k"),
    ("solve", ["--k", "1", "--w", "2"], "--w"),
    ("solve", ["--k", "1", "--b", "3", "--b-over-k", "2"], "--b-over-k"),
    ("solve", ["--E", "100", "--R0", "1e-5", "--gamma", "0.02"], "--nu"),
    ("solve", ["--k", "nan"], "--k"),
    ("solve", ["--k", "1", "--plot", "no/such/folder/x.png"], "--plot"),
    ("fit", ["no_such_file.csv"], "no_such_file.csv"),
    ("fit", ["--workers", "0", __file__], "--workers"),
    ("fit", ["--contact-mask-px", "-1", __file__], "--contact-mask-px"),
    # a size in metres with the default unit um
    ("fit", ["--pixel-size", "0.2e-6", str(Path(__file__).parents[1] / "docs" / "morphologies.png")],
     "--pixel-size"),
]


@pytest.mark.parametrize("command, args, name", BAD, ids=[" ".join([c] + a) for c, a, _ in BAD])
def test_bad_option_exits_2_with_one_line_naming_it(tmp_path, command, args, name):
    done = run(command, *args, *(["--out", tmp_path / "x"] if command != "solve" else []))
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0], done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "x" / "sweep.csv").exists()


def test_help_says_what_the_command_does_with_units_and_exit_codes():
    for command, words in (("sweep", ["[Pa]", "[N/m]", "[m]", "--vary", "profiles_index.csv"]),
                           ("solve", ["--json", "[Pa]", "Laplace pressure"]),
                           ("fit", ["--pixel-size", "[N/m]"])):
        done = run(command, "--help")
        assert done.returncode == 0
        text = " ".join(done.stdout.split())
        assert "exit status: 0" in text and "Room" not in text, command
        for word in words:
            assert word in text, (command, word)


def test_solve_json_round_trips_and_matches_the_api():
    done = run("solve", "--k", 3, "--w", 1.9, "--n", 80, "--json")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    sol = xec_nlp.solve_xec(3, 1.9, n=80)
    assert data["params"] == {"k": 3.0, "w": 1.9, "s": 1.0, "b": 9.0}
    for key in ("h", "R", "contact_radius", "foot_volume", "energy", "hertz", "bulk", "surface",
                "adhesion", "laplace_pressure"):
        assert data["solution"][key] == pytest.approx(sol.as_row()[key], rel=1e-9), key
    assert data["solution"]["contact_angle_micro"] == pytest.approx(np.degrees(sol.contact_angle_micro))
    assert np.allclose(data["profile"], sol.profile, rtol=0, atol=1e-9)
    si = json.loads(run("solve", "--R0", 2e-5, "--gamma", 0.02, "--W", 0.039, "--K", 3000,
                        "--n", 80, "--json").stdout)
    assert si["params"]["k"] == pytest.approx(3.0) and si["si"]["K_Pa"] == pytest.approx(3000)
    assert si["si"]["h_m"] == pytest.approx(si["solution"]["h"] * 2e-5, rel=1e-12)
    tea = json.loads(run("solve", "--k", 3, "--model", "tea", "--json").stdout)
    assert tea["params"]["b"] == "inf" and tea["solution"]["foot_volume"] == 0


def test_solve_table_and_plot(tmp_path):
    png = tmp_path / "one.png"
    done = run("solve", "--k", 3, "--w", 1.9, "--n", 60, "--plot", png)
    assert done.returncode == 0, done.stderr
    sol = xec_nlp.solve_xec(3, 1.9, n=60)
    assert f"| cap height h | {sol.h:.8g} | R0 |" in done.stdout
    assert f"| foot volume dV | {sol.foot_volume:.8g} | R0^3 |" in done.stdout
    assert png.stat().st_size > 10_000


def test_vary_w_sweep_matches_independent_solves(tmp_path):
    out = tmp_path / "w"
    ws = [1.2, 1.5, 1.8, 1.9]
    done = run("sweep", "--vary", "w", "--k", 2, "--w", *ws, "--n", 60, "--model", "xec",
               "--no-figures", "--quiet", "--out", out)
    assert done.returncode == 0, done.stderr
    rows = read_rows(out / "sweep.csv")
    assert sorted(float(r["w"]) for r in rows) == ws
    for r in rows:
        sol = xec_nlp.solve_xec(2.0, float(r["w"]), n=60)
        assert float(r["energy"]) == pytest.approx(sol.energy, rel=1e-8)
        assert float(r["foot_volume"]) == pytest.approx(sol.foot_volume, rel=1e-6, abs=1e-9)
        assert float(r["k"]) == 2.0 and float(r["b"]) == 6.0


def test_grid_writes_every_cell(tmp_path):
    out = tmp_path / "grid"
    ks, ws = [0.5, 2.0, 8.0], [1.5, 1.9]
    done = run("sweep", "--vary", "k", "--vary", "w", "--k", *ks, "--w", *ws, "--n", 40,
               "--quiet", "--out", out)
    assert done.returncode == 0, done.stderr
    rows = read_rows(out / "sweep.csv")
    cells = {(r["model"], float(r["k"]), float(r["w"])) for r in rows}
    assert cells == {(m, k, w) for m in ("xec", "tea") for k in ks for w in ws}
    assert len(rows) == 12 and all(r["success"] == "True" for r in rows)
    assert len(load_profiles(out)) == 12
    for name in ("grid.png", "energy_terms.png", "cap_geometry.png", "morphologies.png"):
        assert (out / name).stat().st_size > 0, name


def test_vary_s_and_b_in_the_api_match_independent_solves():
    for vary, values in (("s", [0.99, 1.2, 1.5]), ("b", [0.5, 6.0, 100.0])):
        sweep = xec_nlp.continuation(values, vary=vary, k=2.0, w=1.9, n=40)
        assert sweep.vary == vary and [getattr(s.params, vary) for s in sweep] == values
        for sol in sweep:
            p = sol.params
            assert sol.energy == pytest.approx(xec_nlp.solve_xec(p.k, p.w, p.s, p.b, n=40).energy,
                                               rel=1e-8)
    with pytest.raises(ValueError, match="needs the rigidity"):
        xec_nlp.continuation([1.2, 1.5], vary="w")
    with pytest.raises(ValueError, match="TEA"):
        xec_nlp.continuation([1.0, 2.0], vary="b", k=1.0, model="tea")


def test_profile_store_round_trip_and_interrupted_tail(tmp_path):
    rng = np.random.default_rng(0)
    profiles = [rng.normal(size=(m, 2)) for m in (5, 9, 3)]
    with ProfileStore(tmp_path) as store:
        keys = [store.append("xec", k, 1.9, 1.0, 3 * k, prof)
                for k, prof in zip((0.5, 1.0, 2.0), profiles)]
    back = load_profiles(tmp_path)
    assert list(back) == keys and all(np.array_equal(back[k], p) for k, p in zip(keys, profiles))
    assert list(read_index(tmp_path)["k"]) == [0.5, 1.0, 2.0]
    with open(tmp_path / "profiles.f8", "ab") as fh:     # a profile half-written when killed
        fh.write(b"\x00" * 24)
    with ProfileStore(tmp_path, resume=True) as store:
        store.append("xec", 4.0, 1.9, 1.0, 12.0, profiles[0])
    back = load_profiles(tmp_path)
    assert len(back) == 4 and np.array_equal(back[keys[2]], profiles[2])
    assert np.array_equal(list(back.values())[3], profiles[0])
    with open(tmp_path / "profiles.f8", "r+b") as fh:    # data lost behind the index: an error
        fh.truncate(8)
    with pytest.raises(ValueError, match="truncated"):
        load_profiles(tmp_path)
    with pytest.raises(ValueError, match="shape"):
        ProfileStore(tmp_path / "new").append("xec", 1, 1, 1, 1, np.zeros(4))


def test_command_reference_page_is_what_the_parsers_say():
    """The docs' command reference is generated from the parsers; it must not drift from
    them: the page holds exactly the generated text, and every option is in it."""
    import argparse
    import pathlib
    import sys

    from xec_nlp.cli import fit, solve, sweep
    root = pathlib.Path(__file__).parent.parent
    sys.path.insert(0, str(root))
    try:
        from scripts.tools.command_reference import END, START, reference
    finally:
        sys.path.remove(str(root))
    page = (root / "docs" / "guide" / "command-reference.md").read_text()
    section = page[page.index(START) + len(START):page.index(END)]
    assert section.strip() == reference().strip(), \
        "re-run python -m scripts.tools.command_reference --write docs/guide/command-reference.md"
    for name, make in (("xec-sweep", sweep.parser), ("xec-solve", solve.parser),
                       ("xec-fit", fit._fit_parser)):
        part = section[section.index(f"#### `{name}`"):]
        part = part[:part.find("#### `", 5) if "#### `" in part[5:] else len(part)]
        for action in make()._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            for option in action.option_strings:
                assert f"`{option}`" in part, (name, option)


def test_meniscus_method_from_the_shell(tmp_path):
    done = run("solve", "--k", 10, "--w", 1.95, "--n", 40, "--method", "meniscus", "--json")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    sol = xec_nlp.solve_xec(10.0, 1.95, n=40, method="meniscus")
    assert data["solution"]["energy"] == pytest.approx(sol.energy, rel=1e-10)
    out = tmp_path / "men"
    done = run("sweep", "--method", "meniscus", "--k", 1, 3, 10, "--n", 30, "--model", "xec",
               "--no-figures", "--quiet", "--out", out)
    assert done.returncode == 0, done.stderr
    rows = read_rows(out / "sweep.csv")
    assert len(rows) == 3 and all(r["success"] == "True" for r in rows)
    bad = run("sweep", "--method", "meniscus", "--b-over-k", "inf", "--out", tmp_path / "x")
    assert bad.returncode == 2 and "--method meniscus" in bad.stderr


def test_split_surfaces_from_the_shell(tmp_path):
    out = tmp_path / "split"
    done = run("sweep", "--vary", "s_gf", "--k", 3, "--w", 1.9, "--s-gf", 0.0, 0.1, 0.2, "--n", 40,
               "--no-figures", "--quiet", "--out", out)
    assert done.returncode == 0, done.stderr
    assert "meniscus method" in done.stderr
    rows = read_rows(out / "sweep.csv")
    assert sorted(float(r["s_gf"]) for r in rows) == [0.0, 0.1, 0.2]
    for r in rows:
        sol = xec_nlp.solve_xec(3.0, 1.9, n=40, s_gf=float(r["s_gf"]), method="meniscus")
        assert float(r["energy"]) == pytest.approx(sol.energy, abs=1e-9)
    si = run("sweep", "--R0", 2e-5, "--gamma", 0.02, "--W", 0.038, "--K", 3000, "--gamma-gf", 0.002,
             "--n", 30, "--no-figures", "--quiet", "--out", tmp_path / "si")
    assert si.returncode == 0, si.stderr
    assert float(read_rows(tmp_path / "si" / "sweep.csv")[0]["s_gf"]) == pytest.approx(0.1)
    bad = run("sweep", "--s-gel", 1.3, "--s-gf", 0.1, "--k", 1, "--out", tmp_path / "x")
    assert bad.returncode == 2 and "film" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    one = run("solve", "--k", 3, "--s-gf", 0.1, "--n", 40, "--json")
    assert json.loads(one.stdout)["params"]["s_gf"] == 0.1


def test_sweep_csv_carries_the_notes(tmp_path):
    """A point's notes travel with its numbers: k below the checked range (1e-3) gets
    one in the CSV's notes column, a point inside it an empty cell."""
    out = tmp_path / "out"
    done = run("sweep", "--kmin", 1e-4, "--kmax", 1e-2, "--nk", 3, "--model", "xec", "--n", 40,
               "--no-figures", "--quiet", "--out", out)
    assert done.returncode == 0, done.stderr
    notes = {round(math.log10(float(r["k"]))): r["notes"] for r in read_rows(out / "sweep.csv")}
    assert "lies outside" in notes[-4] and notes[-3] == notes[-2] == ""   # 1e-3 is inside


def test_the_readmes_two_commands_run_and_resume(tmp_path):
    """``xec-sweep --out sweep_out`` then ``xec-sweep --out sweep_out --resume`` (on a small
    grid that reaches k >= 30, where --method auto solves on the meniscus with n // 4 = 50
    segments: the second command used to exit 2, reading that n as another --n)."""
    import os
    import shutil
    script = shutil.which("xec-sweep", path=os.path.dirname(sys.executable))
    cmd = [script] if script else [sys.executable, "-m", "xec_nlp.cli.sweep"]
    grid = ["--kmin", "1", "--kmax", "100", "--nk", "3"]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    first = subprocess.run(cmd + ["--out", "sweep_out"] + grid, cwd=tmp_path, env=env,
                           capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    out = tmp_path / "sweep_out"
    rows = read_rows(out / "sweep.csv")
    assert len(rows) == 6
    men = [r for r in rows if r["method"] == "meniscus"]
    assert [float(r["k"]) for r in men] == [100.0] and men[0]["n"] == "50"
    assert {r["option_n"] for r in rows} == {"200"} and {r["option_method"] for r in rows} == {"auto"}
    before = {name: (out / name).read_bytes() for name in
              ("sweep.csv", "profiles.f8", "profiles_index.csv")}
    again = subprocess.run(cmd + ["--out", "sweep_out", "--resume"] + grid, cwd=tmp_path,
                           env=env, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert {name: (out / name).read_bytes() for name in before} == before   # nothing redone
    assert (out / "energy_terms.png").stat().st_size > 0
    other = subprocess.run(cmd + ["--out", "sweep_out", "--resume", "--n", "100"] + grid,
                           cwd=tmp_path, env=env, capture_output=True, text=True)
    assert other.returncode == 2 and "--n 200 there, 100 now" in other.stderr
    assert len(other.stderr.strip().splitlines()) == 1, other.stderr


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc (Linux)")
def test_solve_plot_to_a_path_that_cannot_be_written_is_refused_before_the_solve(
        monkeypatch, capsys):
    from xec_nlp.cli.solve import main
    from xec_nlp.solve import api

    def no_solve(*args, **kwargs):
        raise AssertionError("solved before --plot was checked")
    monkeypatch.setattr(api, "solve_xec", no_solve)
    assert main(["--k", "1", "--plot", "/proc/x.png"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--plot /proc/x.png cannot be written" in err, err
    done = run("solve", "--k", 1, "--plot", "/proc/x.png")      # the command as users run it
    assert done.returncode == 2 and "Traceback" not in done.stderr and "--plot" in done.stderr


def test_solve_plot_that_fails_to_save_is_one_line(tmp_path, monkeypatch, capsys):
    """A savefig that fails after the check (a full disk): one line naming --plot, exit 2."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from xec_nlp.cli.solve import main

    def full_disk(self, *args, **kwargs):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(Figure, "savefig", full_disk)
    png = tmp_path / "p.png"
    assert main(["--k", "1", "--n", "30", "--plot", str(png)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines()[-1] == f"xec-solve: --plot {png} cannot be written: No space left on device"
    assert not png.exists()           # the check's probe left no empty file behind
