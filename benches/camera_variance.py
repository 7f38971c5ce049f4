#!/usr/bin/env python3
"""The allocation prediction's missing term, checked on a 1D problem
(docs/performance.md, "What the choice gets wrong"): a camera sample
picks a shading point x in [0, 1], where the light is g(x) = 1 + 3x,
and draws n_1 uniform and n_2 linear (p = 2w) direction samples of the
integrand k(w) = 3w², sharing x. Prints, per counts, the variance of the
camera sample's balance estimate (empirical, 400k camera samples), the
pooled prediction E[∫ f²/m] − Σ n_i (E m_i)² (what the tiles choose
with today) and the full one Var_x(L) + E[∫ f²/m] − Σ n_i E[m_i(x)²].
Needs numpy.
"""
import numpy as np
rng = np.random.default_rng(1)
g = lambda x: 1 + 3 * x          # light varies with the shading point
k = lambda w: 3 * w * w          # integrand over directions, ∫k = 1
p = [lambda w: np.ones_like(w), lambda w: 2 * w]
inv = [lambda u: u, lambda u: np.sqrt(u)]
def est(n, M):
    x = rng.random(M)
    F = np.zeros(M)
    for i, ni in enumerate(n):
        for _ in range(ni):
            w = inv[i](rng.random(M))
            m = sum(nk * p[k_](w) for k_, nk in enumerate(n))
            F += g(x) * k(w) / m
    return x, F
M = 400000
for n in [(1, 0), (2, 0), (1, 1), (0, 2), (2, 2)]:
    x, F = est(n, M)
    emp = F.var()
    # pooled prediction: E[∫ f²/m] − Σ n_i (E m_i)²; integrals by quadrature
    xs = (np.arange(2000) + 0.5) / 2000; ws = xs
    X, W = np.meshgrid(xs, ws, indexing="ij")
    m = sum(nk * p[i](W) for i, nk in enumerate(n))
    f = g(X) * k(W)
    Ef2m = (f * f / m).mean()
    mi = [(f / m * p[i](W)).mean(axis=1) for i in range(2)]   # m_i(x)
    pooled = Ef2m - sum(n[i] * mi[i].mean() ** 2 for i in range(2))
    L = g(xs) * 1.0
    full = L.var() + Ef2m - sum(n[i] * (mi[i] ** 2).mean() for i in range(2))
    print(n, f"empirical {emp:.4f} pooled {pooled:.4f} full {full:.4f}")
