"""README figures of the measurement room: a rendered side view with its fitted
overlay, and a population of ten spheres (gamma and W back from their fits).

    python -m scripts.figures.fit_demo --out docs/measure
"""
import argparse
import os
import warnings

import numpy as np

import xec_nlp
from xec_nlp import plotting
from xec_nlp.measure.fit import library as lib_mod
from xec_nlp.testing import synthetic as syn
from xec_nlp.measure.fit.profile import fit_profile
from xec_nlp.measure.fit.view import fit_image
from xec_nlp.measure.population import fit_population


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="docs/measure")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    warnings.simplefilter("ignore")
    library = lib_mod.default_library()
    model = xec_nlp.XECModel(n=library.n)
    bk = library.b_over_k
    sol = xec_nlp.solve_xec(3.0, 1.85, b=bk * 3.0, n=400)
    img, _ = syn.render_side_view(sol.profile, 30, 0.2, rng=2, psf_px=1.5, tilt_deg=1.5, gradient=0.3,
                                  needle=True, bright_spot=True, glass=(0.8, 1.2))
    fit = fit_image(img, 0.2, library, model=model)
    ax = plotting.plot_edge_map(fit.edge_map, image=img, fit=fit)
    ax.set_title(f"rendered view (true k = 3, w = 1.85, R0 = 30 um): fit k = {fit.k:.3f} ± {fit.k_std:.2g}, "
                 f"w = {fit.w:.4f} ± {fit.w_std:.2g}, R0 = {fit.R0:.3f} um", fontsize=7)
    ax.figure.savefig(os.path.join(args.out, "image_fit.png"), dpi=130, bbox_inches="tight")
    plt.close(ax.figure)
    gamma, W, K = 0.05, 0.09, 2000.0
    rng = np.random.default_rng(4)
    fits = []
    for R0 in np.geomspace(8, 80, 10):
        k = K * R0 * 1e-6 / gamma
        s = xec_nlp.solve_xec(k, W / gamma, b=bk * k, n=400)
        x, z = syn.sample_edge(s.profile, R0, rng=rng, tilt_deg=rng.uniform(-2, 2))
        fits.append(fit_profile(x, z, library, model=model))
    pop = fit_population(fits, K)
    ax = plotting.plot_population(pop)
    ax.figure.tight_layout()
    ax.figure.savefig(os.path.join(args.out, "population.png"), dpi=130)
    print(f"image fit: k = {fit.k:.4f} ± {fit.k_std:.2g}, w = {fit.w:.4f} ± {fit.w_std:.2g}, "
          f"R0 = {fit.R0:.4f} ± {fit.R0_std:.2g} um (true 3, 1.85, 30)")
    print(f"population: gamma = {1e3 * pop.gamma:.2f} ± {1e3 * pop.gamma_std:.2f} mN/m (true 50), "
          f"W = {1e3 * pop.W:.2f} ± {1e3 * pop.W_std:.2f} mN/m (true 90)")


if __name__ == "__main__":
    main()
