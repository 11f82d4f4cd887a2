"""The two standing reports (error against time, stability) run end to end on tiny grids."""
import csv
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).parents[1]


def run(script, *args):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", f"scripts.reports.{script}", *args], check=True,
                          capture_output=True, text=True, env=env, cwd=ROOT)


def test_stability_report_tiny_grid(tmp_path):
    out = tmp_path / "stab"
    res = run("stability", "--out", str(out), "--ns", "25", "--ks", "1", "1000",
              "--ws", "0.5", "1.95", "--bk", "3", "inf")
    rows = list(csv.DictReader(open(out / "stability.csv")))
    assert len(rows) == 2 * 2 * 2
    assert all(r["success"] == "True" for r in rows)
    assert all(float(r["constraint_violation"]) < 1e-6 for r in rows)
    assert all(r["spurious"] == "False" for r in rows)
    assert all(0 <= float(r["largest_turn_deg"]) < 90 for r in rows)  # no folded profile
    assert "Failures: 0" in (out / "stability.md").read_text()
    assert (out / "stability_iterations.png").stat().st_size > 0
    assert "| 25 |" in res.stdout


def test_error_vs_time_report_tiny_grid(tmp_path):
    out = tmp_path / "acc"
    run("error_vs_time", "--out", str(out), "--ns", "25", "50", "100", "--ks", "1",
        "--repeat", "1", "--qn-max", "25")
    rows = list(csv.DictReader(open(out / "error_vs_time.csv")))
    methods = {(r["method"], r["start"]) for r in rows}
    assert {("exact", "cold"), ("exact", "warm"), ("graded", "cold"), ("quasi-Newton", "cold")} <= methods
    exact = sorted((r for r in rows if r["method"] == "exact" and r["start"] == "cold"),
                   key=lambda r: int(r["n"]))
    errors = [float(r["rel_err_U"]) for r in exact]
    assert errors[0] > errors[-1]
    text = (out / "error_vs_time.md").read_text()
    assert "Richardson" in text and "quasi-Newton" in text
    assert (out / "error_vs_time.png").stat().st_size > 0
