"""The landscape queries' first call against a warm solve: ``sensitivity()`` and
``reduced_hessian()`` on a model that has just been built and solved (their Functions
are built with the model), each in a fresh process, medians over ``--repeat`` processes.

    python -m scripts.bench.queries [--n 200] [--repeat 5] [--md PAGE]

Per process: build ``XECModel(n)``, solve cold at ``(k, w = 1.95)``, time three warm
re-solves nearby (their median is the yardstick), then the first ``sensitivity``, the
first ``reduced_hessian`` and a second ``sensitivity``.
"""
import argparse
import json
import statistics
import subprocess
import sys

from .._shared import add_markdown_option, markdown_output

CHILD = """
import json, time, xec_nlp
n, k = {n}, {k}
m = xec_nlp.XECModel(n=n)
sol = m.solve(k, 1.95, b=3 * k)
warm = []
for f in (1.01, 1.02, 1.03):
    t = time.perf_counter(); s = m.solve(k * f, 1.95, b=3 * k * f, warm_start=sol)
    warm.append(time.perf_counter() - t)
out = {{"warm": sorted(warm)[1]}}
for name, query in (("sensitivity", xec_nlp.sensitivity), ("reduced_hessian", xec_nlp.reduced_hessian),
                    ("sensitivity again", xec_nlp.sensitivity)):
    t = time.perf_counter(); query(s, m); out[name] = time.perf_counter() - t
print(json.dumps(out))
"""


def main(argv=None):
    ap = add_markdown_option(argparse.ArgumentParser(description=__doc__.split("\n\n")[0]))
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=5, help="processes per k")
    args = ap.parse_args(argv)
    with markdown_output(args.md, "scripts.bench.queries"):
        print(f"n = {args.n}, w = 1.95, b = 3k; medians of {args.repeat} fresh processes [ms]\n")
        print("| k | warm solve | first sensitivity | ratio | first reduced_hessian | ratio | "
              "sensitivity again |")
        print("|---|---|---|---|---|---|---|")
        for k in (0.3, 3.0, 30.0):
            runs = [json.loads(subprocess.run([sys.executable, "-c", CHILD.format(n=args.n, k=k)],
                                              capture_output=True, text=True,
                                              check=True).stdout.splitlines()[-1])
                    for _ in range(args.repeat)]
            med = {key: 1e3 * statistics.median(r[key] for r in runs) for key in runs[0]}
            print(f"| {k:g} | {med['warm']:.1f} | {med['sensitivity']:.1f} | "
                  f"{med['sensitivity'] / med['warm']:.2f} | {med['reduced_hessian']:.1f} | "
                  f"{med['reduced_hessian'] / med['warm']:.2f} | {med['sensitivity again']:.1f} |")


if __name__ == "__main__":
    main()
