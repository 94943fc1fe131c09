#!/usr/bin/python3
"""The numpy ST-HOSVD a user would write, on the bench's tensor (baseline for fit_bench).

Usage: fit_hosvd_numpy.py TENSOR.f32 VIEWS LIGHTS PIXELS RANK_VIEW RANK_LIGHT REPEATS
Prints one line per run: "numpy_fit_s <seconds> residual_rel <value>".
"""
import sys
import time

import numpy as np


def leading(G, r):
    w, U = np.linalg.eigh(G)
    # eigh is ascending; U[:, ::-1] is a negative-stride view that drops matmul off BLAS.
    return np.ascontiguousarray(U[:, ::-1][:, :r]), w[::-1].copy()


def st_hosvd(D, rv, rl):
    V, L, P = D.shape
    Dv = D.reshape(V, L * P)
    Uv, wv = leading(Dv @ Dv.T, rv)  # numpy runs A @ A.T as SYRK
    D1 = (Uv.T @ Dv).reshape(rv, L, P)
    Gl = np.zeros((L, L), dtype=np.float64)
    for r in range(rv):
        Gl += D1[r] @ D1[r].T
    Ul, wl = leading(Gl, rl)
    T = np.empty((rv, rl, P), dtype=np.float32)
    for r in range(rv):
        np.matmul(Ul.T.astype(np.float32), D1[r], out=T[r])
    return Uv, Ul, T, wv, wl


def main():
    path = sys.argv[1]
    V, L, P, rv, rl, repeats = (int(a) for a in sys.argv[2:8])
    D = np.fromfile(path, dtype=np.float32).reshape(V, L, P)
    Dv = D.reshape(V, L * P)
    total = sum(float(np.dot(Dv[v].astype(np.float64), Dv[v].astype(np.float64))) for v in range(V))
    for _ in range(repeats):
        t0 = time.perf_counter()
        Uv, Ul, T, wv, wl = st_hosvd(D, rv, rl)
        t1 = time.perf_counter()
        resid = (total - float(np.square(T, dtype=np.float64).sum())) / total
        print(f"numpy_fit_s {t1 - t0:.4f} residual_rel {resid:.6e}", flush=True)


if __name__ == "__main__":
    main()
