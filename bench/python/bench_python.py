#!/usr/bin/python3
"""What the Python module costs (bench/README.md, "From Python"), in one run on this machine:

1. evaluate against `ftcmc campaign` on the same points (falsify_hard's design, no histories kept),
   1 and 2 threads: wall time per simulation, medians of --repeats;
2. a law in Python: the paper run flown by the Python PD twin (examples/python/pd_law.py) against the
   C++ PD law it twins (ftcmc_pd_cli bench), per control step, and its own arithmetic alone.

usage: PYTHONPATH=build/python:examples/python bench/python/bench_python.py --cli build/bin/ftcmc \
         --pd-cli build/bin/ftcmc_pd_cli [--runs 400] [--repeats 5]
"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile
import time

import numpy as np

import ftcmc
import pd_law


def median_time(f, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), min(ts), max(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--pd-cli", help="ftcmc_pd_cli (examples/custom_controller), for the C++ PD law's step")
    ap.add_argument("--runs", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    n = a.runs
    c = ftcmc.Campaign("falsify_hard", set={"campaign.runs": n})
    u = c.design()
    print(f"falsify_hard, {n} runs of ndi_rbf_ndo (its campaign's design points and noise), medians of {a.repeats}:")
    print("| threads | ftcmc campaign [ms/sim] | evaluate [ms/sim] | evaluate / campaign |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "c.h5")
        for threads in (1, 2):
            cmd = [a.cli, "campaign", "falsify_hard", "--runs", str(n), "--set", "campaign.variants=ndi_rbf_ndo",
                   "--threads", str(threads), "--out", out, "--force", "--quiet"]
            tc = median_time(lambda: subprocess.run(cmd, check=True), a.repeats)
            te = median_time(lambda: c.evaluate(u, "ndi_rbf_ndo", space="u", noise=0, threads=threads), a.repeats)
            print(f"| {threads} | {1e3 * tc[0] / n:.3f} ({1e3 * tc[1] / n:.3f}-{1e3 * tc[2] / n:.3f}) | "
                  f"{1e3 * te[0] / n:.3f} ({1e3 * te[1] / n:.3f}-{1e3 * te[2] / n:.3f}) | {te[0] / tc[0]:.3f} |")
    # The overhead against the simulations themselves: evaluate's wall time on one thread against the
    # sum of the runs' own wall_time (measured around each flight, inside the run code).
    over = []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        w = c.evaluate(u, "ndi_rbf_ndo", outputs="wall_time", space="u", noise=0, threads=1)
        over.append((time.perf_counter() - t0) / w.sum() - 1)
    print(f"\nevaluate on 1 thread against the sum of the runs' own wall_time: overhead {100 * statistics.median(over):+.2f} % "
          f"(median of {a.repeats}; {100 * min(over):+.2f} .. {100 * max(over):+.2f} %)")
    # The default space, "value": the coordinates found by bisection on the calling thread.
    x = c.values(u)
    tv = median_time(lambda: c.evaluate(x, "ndi_rbf_ndo", space="value", noise=0, threads=2), a.repeats)
    tu = median_time(lambda: c.evaluate(u, "ndi_rbf_ndo", space="u", noise=0, threads=2), a.repeats)
    tc = median_time(lambda: c.coordinates(x), a.repeats)
    print(f"\nspace='value' against 'u' on 2 threads: {1e3 * tv[0] / n:.3f} against {1e3 * tu[0] / n:.3f} ms per simulation "
          f"({100 * (tv[0] / tu[0] - 1):+.2f} %); c.coordinates alone {1e6 * tc[0] / n:.1f} us per point")
    # The fixed cost of a call: one point.
    short = ftcmc.Campaign("smoke", set={"simulation.duration": 60})
    one = short.design(1)
    t1 = median_time(lambda: short.evaluate(one, "ndi", space="u"), 20)
    print(f"\none evaluate call of one point (smoke, ndi): {1e3 * t1[0]:.2f} ms median")

    ftcmc.register_law("pypd", pd_law.PdLaw)
    # The Python arithmetic alone: PdLaw.step called from Python on a typical input, no ftcmc around it.
    import timeit
    ctx = {"G": np.eye(3) * 0.01, "trim_delta_e_rad": -0.05, "trim_delta_a_rad": 0.0, "trim_delta_r_rad": 0.0,
           "delta_e_max_rad": 0.4, "delta_a_max_rad": 0.4, "delta_r_max_rad": 0.4}
    law = pd_law.PdLaw(ctx, {"kp": 100.0, "kd": 20.0})
    x = np.linspace(0.01, 0.17, len(ftcmc.INPUTS))
    k = 100000
    per = min(timeit.repeat(lambda: law.step(x), number=k, repeat=5)) / k
    print(f"\nPdLaw.step alone, called from Python: {1e6 * per:.2f} us per call (best of 5 x {k})")
    print("\nthe paper run (60 s, 200 Hz), history off, medians of", a.repeats)
    print("| law | run [ms] | per control step [us] | status |")
    print("|---|---|---|---|")
    per_step = {}
    for law in ("ndi", "pypd"):
        r = ftcmc.simulate("paper", variant=law, history=False)
        t = median_time(lambda: ftcmc.simulate("paper", variant=law, history=False), a.repeats)
        n_steps = round(r.t_end * 200)
        per_step[law] = t[0] / max(n_steps, 1)
        print(f"| {law} | {1e3 * t[0]:.1f} | {1e6 * per_step[law]:.2f} | {r.status} at {r.t_end:.2f} s |")
    if a.pd_cli:
        out_ndi = subprocess.run([a.cli, "bench", "--variant", "ndi", "--runs", "8", "--threads", "2"], check=True,
                                 capture_output=True, text=True).stdout
        ndi_bench = float(re.search(r"closed-loop control step\s+([0-9.]+) ns", out_ndi).group(1)) * 1e-9
        harness = per_step["ndi"] - ndi_bench  # simulate's set-up and call, per step, against ftcmc bench's loop
        print(f"| ndi (ftcmc bench: the loop alone) | | {1e6 * ndi_bench:.2f} | |")
        out = subprocess.run([a.pd_cli, "bench", "--variant", "pd", "--runs", "8", "--threads", "2"], check=True,
                             capture_output=True, text=True).stdout
        cpp = float(re.search(r"closed-loop control step\s+([0-9.]+) ns", out).group(1)) * 1e-9
        print(f"| pd (the C++ law, ftcmc_pd_cli bench) | | {1e6 * cpp:.2f} | |")
        extra = per_step["pypd"] - harness - cpp
        print(f"\nper control step, the Python twin costs {1e6 * extra:.2f} us more than the C++ law (simulate's own "
              f"set-up, {1e6 * harness:.2f} us per step as measured on ndi, taken off): {1e6 * per:.2f} us its own arithmetic, "
              f"{1e6 * (extra - per):.2f} us the crossing (the GIL, the call, the arrays in and out)")
    # A Python law in evaluate: the workers take turns on the GIL.
    m = 48
    xs = c.sample(m, seed=9)
    t1 = median_time(lambda: c.evaluate(xs, "pypd", threads=1), a.repeats)
    t2 = median_time(lambda: c.evaluate(xs, "pypd", threads=2), a.repeats)
    n1 = median_time(lambda: c.evaluate(xs, "ndi_rbf_ndo", threads=1), a.repeats)
    n2 = median_time(lambda: c.evaluate(xs, "ndi_rbf_ndo", threads=2), a.repeats)
    print(f"\nevaluate of {m} falsify_hard points: pypd {1e3 * t1[0] / m:.2f} ms per simulation on 1 thread, "
          f"{1e3 * t2[0] / m:.2f} on 2 (x{t1[0] / t2[0]:.2f}); ndi_rbf_ndo {1e3 * n1[0] / m:.2f} and {1e3 * n2[0] / m:.2f} (x{n1[0] / n2[0]:.2f})")


if __name__ == "__main__":
    main()
