#!/usr/bin/env python3
"""Reference for `benches/ident.rs`: output-error fit of the lumped steering model
(seed 001 eq. 17, 26) with scipy.optimize.least_squares on the same data and from the same
start as the Rust benchmark.

    python3 benches/scipy_steering.py DATA.csv a11 a12 a21 a22 b1 b2 [--ivp-evals N]

DATA.csv has columns t, v, r, delta_r (SI, non-uniform t; the rudder is held between
samples). The residuals are y - yhat for v and r at every sample, from a free run that starts
at the first measured sample (the initial state is not estimated), the cost their plain sum
of squares -- the same problem the benchmark gives the Rust solver.

Two simulators:
  exact      zero-order-hold discretisation of the linear model on each (non-uniform)
             interval, from one eigendecomposition of A per residual evaluation (vectorised
             over the intervals); run to convergence, three times (median time).
  solve_ivp  RK45 (rtol 1e-7, atol 1e-9) integrated interval by interval, as a nonlinear model
             needs; run for a few evaluations only and extrapolated to the evaluations the
             exact run needed.

Prints one JSON object on stdout.
"""
import json
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares


def load(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    col = {name: data[:, i] for i, name in enumerate(header)}
    return col["t"], np.stack([col["v"], col["r"]], axis=1), col["delta_r"]


def simulate_exact(theta, t, u, x0):
    a = np.array([[theta[0], theta[1]], [theta[2], theta[3]]])
    b = np.array([theta[4], theta[5]])
    lam, vec = np.linalg.eig(a)
    vinv = np.linalg.inv(vec)
    dt = np.diff(t)
    e = np.exp(np.outer(dt, lam))  # (n-1, 2)
    # Phi_k = V diag(e^{lam dt}) V^-1;  Gamma_k = V diag((e^{lam dt} - 1) / lam) V^-1 b
    phi = np.einsum("ij,kj,jl->kil", vec, e, vinv).real
    g = np.where(np.abs(lam) > 1e-12, (e - 1.0) / np.where(lam == 0, 1, lam), dt[:, None])
    gam = np.einsum("ij,kj,j->ki", vec, g, vinv @ b).real
    x = np.empty((len(t), 2))
    x[0] = x0
    for k in range(len(t) - 1):
        x[k + 1] = phi[k] @ x[k] + gam[k] * u[k]
    return x


def simulate_ivp(theta, t, u, x0):
    a = np.array([[theta[0], theta[1]], [theta[2], theta[3]]])
    b = np.array([theta[4], theta[5]])
    x = np.empty((len(t), 2))
    x[0] = x0
    for k in range(len(t) - 1):
        uk = u[k]
        sol = solve_ivp(lambda _t, s: a @ s + b * uk, (t[k], t[k + 1]), x[k],
                        method="RK45", rtol=1e-7, atol=1e-9)
        x[k + 1] = sol.y[:, -1]
    return x


def main():
    args = sys.argv[1:]
    ivp_evals = 8
    if "--ivp-evals" in args:
        i = args.index("--ivp-evals")
        ivp_evals = int(args[i + 1])
        del args[i:i + 2]
    path, theta0 = args[0], np.array([float(v) for v in args[1:7]])
    t, y, u = load(path)
    x0 = y[0].copy()

    calls = {"n": 0}

    def residuals(sim):
        def f(th):
            calls["n"] += 1
            return (y - sim(th, t, u, x0)).ravel()
        return f

    out = {"samples": int(len(t))}
    # The median of three runs (the machine is shared; the Rust side takes a median too).
    times = []
    for _ in range(3):
        calls["n"] = 0
        t0 = time.perf_counter()
        res = least_squares(residuals(simulate_exact), theta0, method="lm", xtol=1e-12,
                            ftol=1e-12)
        times.append(time.perf_counter() - t0)
    el = sorted(times)[1]
    # Every call of the residual function counts (the finite-difference Jacobian's too).
    n_exact = calls["n"]
    out["exact"] = {"time_s": el, "cost": float(np.sum(res.fun ** 2)), "nfev": n_exact,
                    "params": res.x.tolist(), "status": int(res.status)}

    calls["n"] = 0
    t0 = time.perf_counter()
    res2 = least_squares(residuals(simulate_ivp), theta0, method="lm", max_nfev=ivp_evals)
    el2 = time.perf_counter() - t0
    per = el2 / max(calls["n"], 1)
    out["solve_ivp"] = {"time_s": el2, "nfev": calls["n"], "time_per_eval_s": per,
                        "extrapolated_s": per * n_exact, "cost_after": float(np.sum(res2.fun ** 2))}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
