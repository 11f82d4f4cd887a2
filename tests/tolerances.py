"""The tolerances a fitted sphere is judged by in the image tests (test_field, test_transparent)."""


def within(fit, k, w, R0, k_tol=0.10, w_tol=0.02, R0_tol=0.01):
    """k within 10 %, w within 0.02 and R0 within 1 % of the truth, or an error within 2.5
    sigma with that sigma at most 2.5x the tolerance."""
    def ok(value, std, true, tol):
        return abs(value - true) < tol or (abs(value - true) <= 2.5 * std and std <= 2.5 * tol)
    return (ok(fit.k, fit.k_std, k, k_tol * k) and ok(fit.w, fit.w_std, w, w_tol)
            and ok(fit.R0, fit.R0_std, R0, R0_tol * R0))
