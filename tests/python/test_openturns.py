"""ftcmc with OpenTURNS and scipy on the `falsify_hard` box (docs/python.md has the numbers):

- the joint distribution's marginals are ftcmc's, at quantiles, for every kind of dispersion;
- OpenTURNS SubsetSampling on ftcmc agrees with `ftcmc rare` within their stated errors;
- OpenTURNS Sobol' indices on a Saltelli design flown through evaluate equal `ftcmc sensitivity`'s on
  the same rows: the total indices (Jansen's estimator in both) up to the variance normaliser, the
  first-order ones (Saltelli 2010 in ftcmc, which OpenTURNS's Mauntz-Kucherenko estimator equals up
  to the centring of the output) by the exact identity between them;
- scipy's differential_evolution on the margin finds a counterexample that `ftcmc simulate` confirms.
"""
import json
import os
import subprocess

import h5py
import numpy as np
import openturns as ot
import pytest
from scipy.optimize import differential_evolution

import ftcmc
import ftcmc.openturns as fot

CLI = os.environ["FTCMC_CLI"]
DATA = os.environ["FTCMC_DATA_DIR"]
LAW = "ndi_rbf_ndo"


def test_marginals_equal_ftcmcs_at_quantiles(kinds_campaign):
    c = ftcmc.Campaign(kinds_campaign(runs=4, design="mc"))
    X = fot.distribution(c)
    assert list(X.getDescription()) == c.keys
    # away from a choice's cell edges (0.2, 0.7; 1/3, 2/3), where [lo, hi) and inf{x: F(x) >= q} differ
    qs = [1e-6, 0.013, 0.1, 0.25, 0.37, 0.5, 0.64, 0.8, 0.95, 0.999, 1 - 1e-6]
    for j, d in enumerate(c.dispersions):
        m = X.getMarginal(j)
        for q in qs:
            u = np.full((1, c.dim), q)
            mine = c.values(u)[0, j]
            theirs = m.computeQuantile(q)[0]
            assert mine == pytest.approx(theirs, rel=1e-9, abs=1e-12), (d["key"], q, mine, theirs)


def test_subset_sampling_agrees_with_ftcmc_rare(tmp_path):
    out = tmp_path / "rare.h5"
    r = subprocess.run([CLI, "rare", "falsify_hard", "--variant", LAW, "--method", "subset", "--out", str(out), "--seed", "3", "--quiet", "--json",
                        "--samples-per-level", "1000"], check=True, capture_output=True, text=True)
    mine = json.loads(r.stdout)
    c = ftcmc.Campaign("falsify_hard")
    g = fot.function(c, LAW)  # fresh noise for every evaluation, as rare draws it
    event = ot.ThresholdEvent(ot.CompositeRandomVector(g, ot.RandomVector(fot.distribution(c))), ot.LessOrEqual(), 0.0)
    ot.RandomGenerator.SetSeed(3)
    ss = ot.SubsetSampling(event)
    ss.setMaximumOuterSampling(1)
    ss.setBlockSize(1000)  # 1000 samples per level, flown as one batch
    ss.setConditionalProbability(0.1)
    ss.run()
    res = ss.getResult()
    p_ot, cov_ot = res.getProbabilityEstimate(), res.getCoefficientOfVariation()
    p_me, cov_me = mine["pf"], mine["cov"]
    sd = np.hypot(p_ot * cov_ot, p_me * cov_me)
    print(f"SubsetSampling p_f {p_ot:.4g} (CoV {cov_ot:.3f}, {g.getCallsNumber()} simulations, {res.getOuterSampling()} levels), "
          f"ftcmc rare {p_me:.4g} (CoV {cov_me:.3f}, {mine['simulations']} simulations): {abs(p_ot - p_me) / sd:.2f} sd apart")
    assert 1e-4 < p_me < 0.05 and 1e-4 < p_ot < 0.05
    assert abs(p_ot - p_me) <= 2 * sd


def _ot_block_order(a, n, d):
    """Rows of ftcmc's Saltelli design (per base point: A, B, AB^(1..d)) in OpenTURNS's [A; B; E_1..E_d]."""
    a = np.asarray(a)
    if a.ndim == 1:
        return a.reshape(n, d + 2).T.reshape(-1)
    return a.reshape(n, d + 2, a.shape[1]).swapaxes(0, 1).reshape(-1, a.shape[1])


def test_sobol_indices_equal_ftcmc_sensitivity_on_the_same_rows(tmp_path):
    n = 32
    sets = {"campaign.design": "saltelli", "campaign.runs": n, "campaign.variants": LAW}
    out = tmp_path / "saltelli.h5"
    ftcmc.run_campaign("falsify_hard", out, set=sets)
    r = subprocess.run([CLI, "sensitivity", str(out), "--method", "sobol", "--bootstrap", "0", "--no-write", "--json"],
                       check=True, capture_output=True, text=True)
    sens = json.loads(r.stdout)["variants"][0]
    c = ftcmc.Campaign("falsify_hard", set=sets)
    d = c.dim
    assert sens["base_points"] == n
    # the same rows, flown through evaluate: row k (d + 2) + b flies base point k's noise
    u = c.design()
    streams = np.arange(len(u)) // (d + 2)
    y = c.evaluate(u, LAW, outputs="safety_margin", space="u", noise=streams)
    stored = ftcmc.open(out).safety_margin.sel(variant=LAW).values
    assert np.array_equal(y, stored)
    X = ot.Sample(_ot_block_order(c.values(u), n, d))
    Y = ot.Sample(_ot_block_order(y, n, d).reshape(-1, 1))
    jansen = ot.JansenSensitivityAlgorithm(X, Y, n)
    yA = y.reshape(n, d + 2)[:, 0]
    # Jansen's total index in both; OpenTURNS divides by Var(y_A) with 1/(N - 1) and its sums by 2N - 1,
    # ftcmc by the population variance of y_A and y_B together and its sums by 2N.
    ratio = (2 * n - 1) / (2 * n) * np.var(yA, ddof=1) / sens["variance"]
    st_ot = np.array(jansen.getTotalOrderIndices()) * ratio
    st_me = np.array([k["ST"] for k in sens["keys"]])
    assert [k["key"] for k in sens["keys"]] == c.keys
    np.testing.assert_allclose(st_ot, st_me, rtol=1e-10, atol=1e-12)
    # First order: ftcmc's Saltelli (2010) estimator mean(f_B (f_AB - f_A)) / V is OpenTURNS's
    # Mauntz-Kucherenko one on the output centred by its mean mu, plus mu mean(f_AB - f_A).
    mk = np.array(ot.MauntzKucherenkoSensitivityAlgorithm(X, Y, n).getFirstOrderIndices())
    yy = y.reshape(n, d + 2)
    mu = y.mean()
    s_from_ot = (mk * np.var(yA, ddof=1) * (n - 1) + mu * (yy[:, 2:] - yy[:, [0]]).sum(axis=0)) / (n * sens["variance"])
    s_me = np.array([k["S"] for k in sens["keys"]])
    np.testing.assert_allclose(s_from_ot, s_me, rtol=1e-9, atol=1e-12)
    s_jansen = np.array(jansen.getFirstOrderIndices())
    print(f"Saltelli design, N = {n} ({len(u)} runs): key, ST ftcmc, ST OpenTURNS Jansen renormalised, S ftcmc, "
          "S from OpenTURNS Mauntz-Kucherenko, S OpenTURNS Jansen (another estimator)")
    for k, a, b, s1, s2, s3 in zip(c.keys, st_me, st_ot, s_me, s_from_ot, s_jansen):
        print(f"  {k:28s} {a:10.6f} {b:10.6f} {s1:10.4f} {s2:10.4f} {s3:10.4f}")


def test_differential_evolution_finds_a_counterexample(tmp_path):
    c = ftcmc.Campaign("falsify_hard")
    bounds = c.bounds()

    flown = [0]

    def margin(xt):  # vectorized: xt is (d, population)
        flown[0] += xt.shape[1]
        return c.evaluate(np.ascontiguousarray(xt.T), LAW, outputs="safety_margin", noise=("fixed", 0))

    best = {"f": np.inf}

    def stop(xk, convergence=0):
        best["f"] = min(best["f"], float(margin(np.atleast_2d(xk).T)[0]))
        return best["f"] <= 0  # a failure found: the search is done

    res = differential_evolution(margin, bounds, vectorized=True, popsize=6, maxiter=12, seed=11, polish=False,
                                 updating="deferred", callback=stop, tol=0)
    x = res.x
    m = c.evaluate(np.atleast_2d(x), LAW, outputs="safety_margin", noise=("fixed", 0))[0]
    print(f"differential_evolution: margin {m:.4g} after {flown[0]} simulations ({res.nit} generations) at", dict(zip(c.keys, np.round(x, 4))))
    assert m <= 0, f"no counterexample in {flown[0]} simulations (best margin {m})"
    # the CLI flies the same point (its values set, the noise of stream 0, the campaign's criteria) to the same failure
    out = tmp_path / "counterexample.h5"
    sets = [f"{k}={v!r}" for k, v in zip(c.keys, x.tolist())]
    sets += [f"seeds.seed={c.seed}", "seeds.run=0", "failure.attitude_error_deg=10", "failure.heading_error_deg=30"]
    subprocess.run([CLI, "simulate", os.path.join(DATA, "scenarios", "paper.ini"), "--set", f"controller.variant={LAW}",
                    *[a for kv in sets for a in ("--set", kv)], "--out", str(out), "--quiet"], check=True)
    with h5py.File(out) as f:
        assert f["metrics/safety_margin"][0] == m
        assert f.attrs["status"] != b"ok" and f.attrs["status"] != "ok"
