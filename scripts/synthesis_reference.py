#!/usr/bin/env python3
"""Reference timings for Theorem 2 (docs/synthesis.md#theorem-2) with CVXPY + Clarabel (and SCS), for docs/synthesis.md.

Builds the paper plant by hand (docs/model.md#error-model: masses 9.58/9.56/9.58e4 kg repeated, rho 1/0.8/0.6
repeated, kappa 8e4, b 0.0622, c 0.00187, v* = cruise speed, L = 3e4 [0, I]) and solves:

  full-minlambda : the issue's reference: min lambda s.t. full 6n x 6n Omega <= -eps I,
                   H1, H2 >= eps I (unscaled, as in the independent attempt).
  reduced-feas   : the 4n x 4n reduced form at lambda = 1e-5, feasibility, with the same
                   power-of-two scaling as lmi-synth (inputs and disturbance by 2^17).
  min-gain       : lmi-synth's default objective on the reduced form (decay 1, h1_min 1e-3,
                   lambda 1e-5), same scaling.

Usage: python3 scripts/synthesis_reference.py N [form ...] [--solver CLARABEL|SCS]
Prints one line per form: form, n, status, solver time, wall time, iterations, max|K|.
Requires: pip install cvxpy clarabel scs
"""
import sys
import time

import cvxpy as cp
import numpy as np


def plant(n, v_star):
    base = [9.58e4, 9.56e4, 9.58e4]
    rb = [1.0, 0.8, 0.6]
    m = np.array([base[i % 3] for i in range(n)])
    rho = np.array([rb[i % 3] for i in range(n)])
    kappa, b, c, lb = 8e4, 0.0622, 0.00187, 3e4
    T = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    T[0, 0] = T[-1, -1] = 1.0
    if n == 1:
        T[0, 0] = 0.0
    Minv = np.diag(1 / m)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -kappa * Minv @ T
    A22 = -b * np.eye(n)
    A22[0, 0] -= 2 * m.sum() * c * v_star / m[0]
    A[n:, n:] = A22
    B = np.vstack([np.zeros((n, n)), Minv])
    return A, B, B @ np.diag(rho), lb * Minv


def v_cruise():
    a, t, d = 0.8, 150.0, 2265.3
    return (a * t - np.sqrt((a * t) ** 2 - 4 * a * d)) / 2


def sym(x):
    return x + x.T


def solve(prob, solver):
    t0 = time.perf_counter()
    if solver == "CLARABEL":
        prob.solve(solver=cp.CLARABEL, direct_solve_method="faer", max_threads=2)
    else:
        prob.solve(solver=cp.SCS, eps_abs=1e-8, eps_rel=1e-8, max_iters=100000)
    wall = time.perf_counter() - t0
    st = prob.solver_stats
    return prob.status, st.solve_time, wall, st.num_iters


def run(n, form, solver):
    A, B, Brho, LB = plant(n, v_cruise())
    eps = 1e-6
    N = 2 * n
    if form == "full-minlambda":
        H1 = cp.Variable((N, N), symmetric=True)
        H2 = cp.Variable((n, n), symmetric=True)
        H3 = cp.Variable((n, N))
        lam = cp.Variable()
        Om = cp.bmat([
            [sym(A @ H1 + Brho @ H3), -B, np.zeros((N, n)), H1],
            [-B.T, -sym(H2 @ LB), -H2, np.zeros((n, N))],
            [np.zeros((n, N)), -H2, -lam * np.eye(n), np.zeros((n, N))],
            [H1, np.zeros((N, n)), np.zeros((N, n)), -np.eye(N)],
        ])
        d = Om.shape[0]
        cons = [0.5 * (Om + Om.T) << -eps * np.eye(d), H1 >> eps * np.eye(N), H2 >> eps * np.eye(n)]
        prob = cp.Problem(cp.Minimize(lam), cons)
    else:
        s = 2.0 ** 17  # lmi-synth's scaling of inputs and disturbance channel (T = I here)
        Ab, Bb, Brb = A, B * s, Brho * s
        lam = 1e-5 * s * s
        R = Bb @ np.linalg.inv(LB) @ np.linalg.inv(LB) @ Bb.T / lam
        H1 = cp.Variable((N, N), symmetric=True)
        H3 = cp.Variable((n, N))
        W = sym(Ab @ H1 + Brb @ H3) + R
        cons = []
        obj = cp.Minimize(0)
        if form == "min-gain":
            W = W + 2.0 * H1
            g = cp.Variable()
            cons += [H1 >> 1e-3 * np.eye(N)]
            G = cp.bmat([[H1, H3.T], [H3, g * np.eye(n)]])
            cons += [0.5 * (G + G.T) >> 0]
            obj = cp.Minimize(g)
        Om = cp.bmat([[W, H1], [H1, -np.eye(N)]])
        cons += [0.5 * (Om + Om.T) << -eps * np.eye(2 * N), H1 >> eps * np.eye(N)]
        prob = cp.Problem(obj, cons)
    status, tsolve, wall, it = solve(prob, solver)
    kmax = float("nan")
    if H1.value is not None and H3.value is not None:
        K = H3.value @ np.linalg.inv(H1.value)
        if form != "full-minlambda":
            K = K * 2.0 ** 17
        kmax = np.abs(K).max()
    print(f"{form:15s} n={n:3d} {solver:8s} status={status:18s} solver_time={tsolve:8.3f}s "
          f"wall={wall:8.3f}s iters={it} max|K|={kmax:.3e}", flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    solver = "CLARABEL"
    if "--solver" in args:
        i = args.index("--solver")
        solver = args[i + 1]
        del args[i:i + 2]
    n = int(args[0]) if args else 3
    forms = args[1:] or ["full-minlambda", "reduced-feas", "min-gain"]
    for f in forms:
        run(n, f, solver)
