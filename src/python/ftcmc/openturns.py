"""ftcmc for OpenTURNS: a campaign's joint distribution and the simulator as an ot.Function.

    import openturns as ot, ftcmc, ftcmc.openturns as fot
    c = ftcmc.Campaign("falsify_hard")
    X = fot.distribution(c)                       # ot.ComposedDistribution, independent marginals
    g = fot.function(c, "ndi_rbf_ndo")            # safety_margin, evaluated in batches on the threads
    event = ot.ThresholdEvent(ot.CompositeRandomVector(g, ot.RandomVector(X)), ot.LessOrEqual(), 0.0)
    ss = ot.SubsetSampling(event); ss.run()

The marginals are ftcmc's own (uniform, normal, truncnormal, loguniform, choice as UserDefined,
const as Dirac), with the same quantiles. Each evaluation draws fresh noise and gusts (noise="fresh"),
as `ftcmc rare` does, so an estimate is of the joint probability over the dispersions and the noise.
"""
import math

import numpy as np
import openturns as ot


def marginal(d):
    """The OpenTURNS distribution of one of Campaign.dispersions."""
    k, p = d["kind"], d["params"]
    if k == "uniform":
        return ot.Uniform(p[0], p[1])
    if k == "normal":
        return ot.Normal(p[0], p[1])
    if k == "truncnormal":
        return ot.TruncatedNormal(p[0], p[1], p[2], p[3])
    if k == "loguniform":
        return ot.LogUniform(math.log(p[0]), math.log(p[1]))
    if k == "choice":
        values = p if d["numeric"] else list(range(len(d["choices"])))  # a word choice: its index, as /runs stores it
        return ot.UserDefined([[float(v)] for v in values], [float(w) for w in d["weights"]])
    if k == "const":
        return ot.Dirac([float(p[0]) if p else 0.0])
    raise ValueError(f"{d['key']}: no OpenTURNS marginal for {d['text']}")


def distribution(c):
    """The campaign's joint distribution: its marginals with the independent copula (ftcmc draws the keys
    independently), described by the keys."""
    ms = []
    for d in c.dispersions:
        m = marginal(d)
        m.setDescription([d["key"]])
        ms.append(m)
    j = ot.ComposedDistribution(ms)
    j.setDescription(c.keys)
    return j


def function(c, variant=None, output="safety_margin", noise="fresh", threads=0):
    """The simulator as an ot.Function of the keys' values (c.keys, in c.units) to one output (a /runs
    metric), evaluated in batches through c.evaluate on `threads` threads. noise: as Campaign.evaluate
    ("fresh": new noise for every evaluation; ("fixed", k) for a deterministic function)."""
    variant = c.variants[0] if variant is None else variant

    def batch(x):
        y = c.evaluate(np.asarray(x), variant, outputs=(output,), space="value", noise=noise, threads=threads)
        return y

    f = ot.PythonFunction(c.dim, 1, func_sample=batch)
    f.setInputDescription(c.keys)
    f.setOutputDescription([output])
    return ot.Function(f)
