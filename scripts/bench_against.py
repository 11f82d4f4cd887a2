"""Run a benchmark script on an older commit and on this checkout, back to back.

    python scripts/bench_against.py [--rounds N] REV scripts.bench.core [-- ARGS...]

(``--rounds`` before REV: everything after the script is the script's; the
script is a module name or its path, ``scripts/bench/core.py``.)

The older commit is checked out into a temporary git worktree; the script (this
checkout's copy, so both runs measure the same thing) runs once with that tree's
``xec_nlp`` on the import path and once with this checkout's, alternately
``--rounds`` times, so both see the same machine load.  Prints each run's output
under a heading naming the tree.  A script that imports names an older release
lacks fails on it (the benchmarks use the public API, which older releases
share).  Needs git.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(folder, module, args):
    """``python -m module args`` with ``folder`` first on the import path."""
    env = {key: v for key, v in os.environ.items() if key != "PYTHONPATH"}
    done = subprocess.run([sys.executable, "-m", module, *args], cwd=folder, env=env,
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{module} failed with {folder}'s xec_nlp:\n{done.stderr[-2000:]}")
    return done.stdout


def module_name(script):
    """``scripts.bench.core`` from itself or from ``scripts/bench/core.py``."""
    if script.endswith(".py"):
        return os.path.relpath(os.path.join(HERE, script), HERE)[:-3].replace(os.sep, ".")
    return script


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rev", help="the older commit (hash, tag, HEAD~3, ...)")
    ap.add_argument("script", help="benchmark script, relative to the checkout")
    ap.add_argument("--rounds", type=int, default=1, help="alternations (default 1)")
    ap.add_argument("args", nargs=argparse.REMAINDER, help="arguments of the script, after --")
    opts = ap.parse_args()
    args = opts.args[1:] if opts.args[:1] == ["--"] else opts.args
    module = module_name(opts.script)
    sha = subprocess.run(["git", "rev-parse", "--short", opts.rev], cwd=HERE, check=True,
                         capture_output=True, text=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        old = os.path.join(tmp, "old")
        subprocess.run(["git", "worktree", "add", "--detach", old, sha], cwd=HERE, check=True,
                       capture_output=True)
        # the old tree's package beside this checkout's scripts
        mixed = os.path.join(tmp, "mixed")
        os.makedirs(mixed)
        os.symlink(os.path.join(old, "xec_nlp"), os.path.join(mixed, "xec_nlp"))
        os.symlink(os.path.join(HERE, "scripts"), os.path.join(mixed, "scripts"))
        try:
            for r in range(opts.rounds):
                for label, folder in ((f"old ({sha})", mixed), ("new (this checkout)", HERE)):
                    print(f"\n### {label}, round {r + 1}: {module} {' '.join(args)}\n")
                    print(run(folder, module, args), flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", old], cwd=HERE,
                           capture_output=True)


if __name__ == "__main__":
    main()
