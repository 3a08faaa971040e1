"""Time a 2.1 s running plan (7 strides of 0.22 s support + 0.08 s flight, all phases)
returned to Python as 1 kHz numpy arrays, against a baseline measured in the same run.

Usage: python python/bench/plan_run.py [--reps N]

Baseline: numpy evaluating the linear-inverted-pendulum closed form (cosh/sinh) for the
same 2101 samples in x and y: the cheapest "plan" one could hand to Python.
"""

import argparse
import statistics
import time

import numpy as np

import ezr

INERTIA = [[5.2, -0.35, 0.42], [-0.35, 4.9, -0.28], [0.42, -0.28, 1.1]]


def lipm_baseline():
    t = np.arange(2101) * 0.001
    w = np.sqrt(9.81 / 0.78)
    c, s = np.cosh(w * t), np.sinh(w * t)
    return 0.01 + (-0.1 - 0.01) * c + 1.1 / w * s, 0.07 * c - 0.12 / w * s


def timeit(f, reps):
    for _ in range(20):
        f()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * 1e3, min(ts) * 1e3


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=500)
    a = ap.parse_args()
    body = ezr.RigidBody(60.0, INERTIA)
    run = lambda: ezr.plan_run(body, strides=7, support_time=0.22)
    r = run()
    assert len(r.t) == 2101 and abs(r.t[-1] - 2.1) < 1e-12
    for name, f in [("ezr.plan_run 2.1 s, 2101 samples", run), ("baseline: numpy LIPM closed form", lipm_baseline)]:
        med, lo = timeit(f, a.reps)
        print(f"{name:40s} median {med:.3f} ms   min {lo:.3f} ms   ({a.reps} runs)")


if __name__ == "__main__":
    main()
