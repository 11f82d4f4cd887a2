"""How much of a fit's error is the model's own discretisation: noise-free edges.

    python -m scripts.reports.fit_model_bias

Edges of accurate profiles (meniscus method, n = 100, error ~1e-10) sampled densely
with 1e-4 R0 of noise, R0 = 60, fitted with the default fit model (full profile,
n = 100), the full profile at n = 400 and the meniscus method at n = 50; the
library (k 0.05-500 x w 1-1.98, n = 100) only gives the start.
"""
import time

import numpy as np

import xec_nlp
from xec_nlp.measure.fit import library as lib_mod
from xec_nlp.testing import synthetic as syn
from xec_nlp.measure.fit.profile import fit_profile
from xec_nlp.solve.meniscus_model import MeniscusModel
from xec_nlp.model.params import b_over_k_from_poisson


def main():
    bk = b_over_k_from_poisson(0.48)
    lib = lib_mod.build_library(np.geomspace(0.05, 500, 25), np.linspace(1.0, 1.98, 8), n=100)
    models = (("profile, n = 100 (default)", xec_nlp.XECModel(n=100)),
              ("profile, n = 400", xec_nlp.XECModel(n=400)),
              ("meniscus, n = 50", MeniscusModel(n=50)))
    print("| k | w | fit model | k error | w error | w sigma | R0 error | time [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for k, w in ((150.0, 1.7), (30.0, 1.9), (3.0, 1.85)):
        truth = MeniscusModel(n=100).solve(k, w, b=bk * k)
        x, z = syn.sample_edge(truth.profile, 60.0, noise=1e-4, rng=0, sphere_points=1500,
                               glass_points=200)
        for name, model in models:
            t0 = time.perf_counter()
            f = fit_profile(x, z, lib, model=model)
            print(f"| {k:g} | {w:g} | {name} | {f.k / k - 1:+.2%} | {f.w - w:+.4f} | {f.w_std:.1e} | "
                  f"{f.R0 / 60 - 1:+.1e} | {time.perf_counter() - t0:.1f} |", flush=True)


if __name__ == "__main__":
    main()
