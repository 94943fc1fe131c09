#!/usr/bin/python3
"""The numpy ST-HOSVD a user would write, on the bench's tensor (baseline for fit_bench).

Usage:
  fit_hosvd_numpy.py TENSOR.f32 VIEWS LIGHTS PIXELS RANK_VIEW RANK_LIGHT REPEATS
      compute only, the tensor already in memory; one line per run:
      "numpy_fit_s <seconds> residual_rel <value>"
  fit_hosvd_numpy.py --process DATA.npy RANK_VIEW RANK_LIGHT OUT_DIR
      the whole process a user runs: load a (views, lights, height, width, channels) .npy
      (`btf dataset export`), fit, save U_view, U_light and the basis as .npy files.
Both print "numpy_blas <libraries>": the BLAS/LAPACK libraries numpy actually mapped.
"""
import os
import re
import sys
import time

import numpy as np


def blas_libraries():
    # What the dynamic loader mapped after a matmul has run: the BLAS numpy really calls
    # (Debian's numpy links libblas.so.3, which the alternatives point at OpenBLAS or the
    # reference BLAS).
    a = np.ones((64, 64))
    a @ a
    with open("/proc/self/maps") as f:
        libs = sorted(set(re.findall(r"(/\S*(?:blas|lapack)\S*\.so\S*)", f.read())))
    return " ".join(os.path.realpath(p) for p in libs) or "none found"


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


def process(path, rv, rl, out):
    t0 = time.perf_counter()
    data = np.load(path)
    V, L = data.shape[:2]
    D = np.nan_to_num(data.reshape(V, L, -1), copy=False)
    t1 = time.perf_counter()
    Uv, Ul, T, _, _ = st_hosvd(D, rv, rl)
    t2 = time.perf_counter()
    os.makedirs(out, exist_ok=True)
    np.save(os.path.join(out, "U_view.npy"), Uv.astype(np.float32))
    np.save(os.path.join(out, "U_light.npy"), Ul.astype(np.float32))
    np.save(os.path.join(out, "basis.npy"), T)
    t3 = time.perf_counter()
    print(f"numpy_process load_s {t1 - t0:.4f} fit_s {t2 - t1:.4f} save_s {t3 - t2:.4f}",
          flush=True)


def main():
    print(f"numpy_blas {blas_libraries()}", flush=True)
    if sys.argv[1] == "--process":
        process(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5])
        return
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
