#!/usr/bin/env python3
"""Writes claims_golden.json: fixtures for the claims C1-C3, C5 and C6, with what an
independent reader expects of each, computed by scipy, statsmodels and pingouin:

- each fixture is a pair of result sets over structures 0..9, 5 runs per structure, drawn
  from a seeded numpy generator so that the per-structure differences have spread (the
  paired t is defined and decides, not the Wilcoxon fallback);
- per fixture: the one-sided paired t p-values on the per-structure means in both
  directions (scipy `ttest_rel`), Hedges' g of the means and its 95% interval (pingouin
  `compute_effsize`, `compute_esci`), for C3 the paired TOST p at +-10% of the specialized
  mean (statsmodels `ttost_paired`), and the verdict and deciding p that the report's stated
  rule gives with those p-values (alpha 0.05);
- the exact 95% interval of a proportion and the one-sided exact binomial p against 1/2
  (scipy `binomtest`), which decide C5 and C6.

The script checks that every fixture reaches the outcome it is named for, so the set of
fixtures covers holds, contradicted and not shown of each claim.

Run once (values are committed): python3 make_claims_golden.py > claims_golden.json
Made with scipy 1.17.1, statsmodels 0.15.0, pingouin 0.7.0 and numpy on CPython 3.11.
"""

import json
import sys

import numpy as np
import pingouin
import scipy
import statsmodels
from scipy import stats
from statsmodels.stats.weightstats import ttost_paired

ALPHA = 0.05
rng = np.random.default_rng(20261216)
# A structure effect shared by both sets of a fixture (common random numbers).
BASE = rng.normal(3000, 300, 10)


def runs(shift, sd=150.0):
    """Five runs per structure around BASE + shift[s]."""
    shift = np.broadcast_to(np.asarray(shift, dtype=float), (10,))
    return [list(BASE[s] + shift[s] + rng.normal(0, sd, 5)) for s in range(10)]


def means(sets):
    return np.array([np.mean(v) for v in sets])


def paired(a, b):
    ma, mb = means(a), means(b)
    greater = stats.ttest_rel(ma, mb, alternative="greater").pvalue
    less = stats.ttest_rel(ma, mb, alternative="less").pvalue
    g = pingouin.compute_effsize(ma, mb, eftype="hedges")
    ci = pingouin.compute_esci(g, nx=10, ny=10, eftype="hedges", decimals=12)
    return ma, mb, float(greater), float(less), float(g), [float(ci[0]), float(ci[1])]


def directional(claim, name, a, b, expect, every=False):
    ma, mb, greater, less, g, ci = paired(a, b)
    if greater < ALPHA:
        verdict, p = "holds", greater
        if every and not all(ma > mb):
            verdict = "not shown"
    elif less < ALPHA:
        verdict, p = "contradicted", less
    else:
        verdict, p = "not shown", greater
    assert verdict == expect, (claim, name, verdict, greater, less)
    return {
        "claim": claim,
        "name": name,
        "a": a,
        "b": b,
        "p_greater": greater,
        "p_less": less,
        "hedges_g": g,
        "hedges_ci": ci,
        "verdict": verdict,
        "deciding_p": p,
        "deciding_test": "paired t",
    }


def c3(name, conv, spec, expect):
    mc, ms, better, worse, g, ci = paired(conv, spec)
    margin = 0.1 * float(np.mean(ms))
    tost = float(ttost_paired(mc, ms, -margin, margin)[0])
    test = "paired t"
    if better < ALPHA:
        verdict, p = "contradicted", better
    elif worse < ALPHA:
        verdict, p = "holds", worse
    elif tost < ALPHA:
        verdict, p, test = "holds", tost, "paired TOST"
    else:
        verdict, p = "not shown", better
    assert verdict == expect, ("C3", name, verdict, better, worse, tost)
    return {
        "claim": "C3",
        "name": name,
        "a": conv,
        "b": spec,
        "p_greater": better,
        "p_less": worse,
        "p_tost": tost,
        "hedges_g": g,
        "hedges_ci": ci,
        "verdict": verdict,
        "deciding_p": p,
        "deciding_test": test,
    }


fixtures = []
# C1: specialized (a) against non-specialized (b).
fixtures.append(directional("C1", "holds", runs(300), runs(0), "holds"))
fixtures.append(directional("C1", "contradicted", runs(-300), runs(0), "contradicted"))
# Differences that change sign from structure to structure.
fixtures.append(
    directional("C1", "not shown", runs([60.0, -60.0] * 5, sd=50), runs(0, sd=50), "not shown")
)
# C2: CONE (a) against conventional NE (b); "every structure" is part of the claim.
fixtures.append(directional("C2", "holds", runs(800), runs(0), "holds", every=True))
fixtures.append(
    directional("C2", "contradicted", runs(-500), runs(0), "contradicted", every=True)
)
behind_in_3 = [500.0] * 10
behind_in_3[3] = -400.0
fixtures.append(
    directional(
        "C2", "not shown: behind in structure 3", runs(behind_in_3), runs(0), "not shown", every=True
    )
)
# C3: conventional NE (a) against specialized (b).
fixtures.append(c3("contradicted", runs(600), runs(0), "contradicted"))
fixtures.append(c3("holds: worse", runs(-600), runs(0), "holds"))
spec = runs(0)
# Equivalent: each conventional run within a few RRVG of the specialized one, in both
# directions, so neither one-sided t is significant and the TOST at +-300 is.
conv = [[x + d for x, d in zip(v, rng.normal(0, 30, 5))] for v in spec]
fixtures.append(c3("holds: equivalent", conv, spec, "holds"))
fixtures.append(c3("not shown", runs([800.0, -800.0] * 5, sd=50), runs(0, sd=50), "not shown"))

proportions = []
for k, n in [(0, 5), (5, 5), (9, 10), (1, 10), (8, 10), (10, 10), (6, 6), (12, 20), (15, 20)]:
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
    proportions.append(
        {
            "k": k,
            "n": n,
            "ci_low": float(ci.low),
            "ci_high": float(ci.high),
            "p_greater": float(stats.binomtest(k, n, 0.5, alternative="greater").pvalue),
            "p_less": float(stats.binomtest(k, n, 0.5, alternative="less").pvalue),
        }
    )

json.dump(
    {
        "made_with": {
            "scipy": scipy.__version__,
            "statsmodels": statsmodels.__version__,
            "pingouin": pingouin.__version__,
            "numpy": np.__version__,
        },
        "fixtures": fixtures,
        "proportions": proportions,
    },
    sys.stdout,
    indent=1,
)
sys.stdout.write("\n")
