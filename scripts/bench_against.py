"""Run a benchmark script on an older commit and on this checkout, back to back.

    python scripts/bench_against.py [--rounds N] REV scripts/bench_core.py [-- ARGS...]

(``--rounds`` before REV: everything after the script is the script's.)

The older commit is checked out into a temporary git worktree; the script (this
checkout's copy, so both runs measure the same thing) runs once with that tree's
``xec_nlp`` first on the import path and once with this checkout's, alternately
``--rounds`` times, so both see the same machine load.  Prints each run's output
under a heading naming the tree.  Needs git.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(tree, script, args, env_extra):
    env = dict(os.environ, PYTHONPATH=tree, **env_extra)
    done = subprocess.run([sys.executable, script, *args], cwd=tree, env=env,
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{script} failed in {tree}:\n{done.stderr[-2000:]}")
    return done.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rev", help="the older commit (hash, tag, HEAD~3, ...)")
    ap.add_argument("script", help="benchmark script, relative to the checkout")
    ap.add_argument("--rounds", type=int, default=1, help="alternations (default 1)")
    ap.add_argument("args", nargs=argparse.REMAINDER, help="arguments of the script, after --")
    opts = ap.parse_args()
    args = opts.args[1:] if opts.args[:1] == ["--"] else opts.args
    script = os.path.join(HERE, opts.script)
    sha = subprocess.run(["git", "rev-parse", "--short", opts.rev], cwd=HERE, check=True,
                         capture_output=True, text=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        old = os.path.join(tmp, "old")
        subprocess.run(["git", "worktree", "add", "--detach", old, sha], cwd=HERE, check=True,
                       capture_output=True)
        try:
            for r in range(opts.rounds):
                for label, tree in ((f"old ({sha})", old), ("new (this checkout)", HERE)):
                    print(f"\n### {label}, round {r + 1}: {opts.script} {' '.join(args)}\n")
                    print(run(tree, script, args, {}), flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", old], cwd=HERE,
                           capture_output=True)


if __name__ == "__main__":
    main()
