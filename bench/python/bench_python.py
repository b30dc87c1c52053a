#!/usr/bin/python3
"""What the Python module costs (bench/README.md, "From Python"), in one run on this machine:

1. evaluate against `ftcmc campaign` on the same points (falsify_hard's design, no histories kept),
   1 and 2 threads: wall time per simulation, medians of --repeats;
2. a law in Python: the paper run flown by the Python PD twin (examples/python/pd_law.py), by a law
   that returns constants (the crossing alone), and the C++ ndi, per control step.

usage: PYTHONPATH=build/python:examples/python bench/python/bench_python.py --cli build/bin/ftcmc [--runs 400]
"""
import argparse
import os
import statistics
import subprocess
import tempfile
import time

import numpy as np

import ftcmc
import pd_law


class Constant(ftcmc.Law):
    """The trim surfaces, always: what a Python step costs without any arithmetic of its own."""

    def __init__(self, context, settings):
        super().__init__(context, settings)
        self.u = np.array([context["trim_delta_e_rad"], context["trim_delta_a_rad"], context["trim_delta_r_rad"]])

    def step(self, x):
        return self.u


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
    # The fixed cost of a call: one point.
    short = ftcmc.Campaign("smoke", set={"simulation.duration": 60})
    one = short.design(1)
    t1 = median_time(lambda: short.evaluate(one, "ndi", space="u"), 20)
    print(f"\none evaluate call of one point (smoke, ndi): {1e3 * t1[0]:.2f} ms median")

    ftcmc.register_law("pypd", pd_law.PdLaw)
    ftcmc.register_law("constant", Constant)
    steps = 12000  # the paper run: 60 s at 200 Hz
    print("\nthe paper run (60 s, 200 Hz), history off, medians of", a.repeats)
    print("| law | run [ms] | per control step [us] | status |")
    print("|---|---|---|---|")
    for law in ("ndi", "pypd", "constant"):
        r = ftcmc.simulate("paper", variant=law, history=False)
        t = median_time(lambda: ftcmc.simulate("paper", variant=law, history=False), a.repeats)
        n_steps = round(r.t_end * 200)
        print(f"| {law} | {1e3 * t[0]:.1f} | {1e6 * t[0] / max(n_steps, 1):.2f} | {r.status} at {r.t_end:.2f} s |")


if __name__ == "__main__":
    main()
