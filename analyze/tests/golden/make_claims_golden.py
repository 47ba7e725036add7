#!/usr/bin/env python3
"""Writes claims_golden.json: fixtures for the claims C1-C3, C5 and C6, with what an
independent reader expects of each, computed by scipy, statsmodels and pingouin:

- each fixture is a pair of result sets over structures 0..9, 5 runs per structure, drawn
  from a seeded numpy generator so that the per-structure differences have spread (the
  paired t is defined and decides, not the Wilcoxon fallback);
- per fixture: the one-sided paired t p-values on the per-structure means in both
  directions (scipy `ttest_rel`), the paired effect: Cohen's d_z of the per-structure
  differences (numpy) with its 90% interval (scipy's noncentral t inverted with `brentq`)
  and the mean difference with its 90% interval (`ttest_rel(...).confidence_interval(0.90)`),
  the smallest d_z the design detects with 80% power (statsmodels `TTestPower.power` solved
  with `brentq`), for C3 the paired TOST p at +-10% of the specialized mean (statsmodels
  `ttost_paired`), and the verdict, deciding test and deciding p that the report's stated
  rule gives with those p-values (alpha 0.05); fixtures where the design cannot decide
  (two structures; C2 on nine), and one of constant differences, where the paired t is
  undefined and scipy's `wilcoxon` decides;
- C5 and C6: counts of runs showing the caste, decided by the one-sided exact binomial test
  against 1/2 (scipy `binomtest`), with the exact 90% interval, and "cannot be decided" where
  no count of the runs is significant;
- C4: the fewest runs per group type at which 26 alternatives over 10 structures can reach
  significance, from scipy's `mannwhitneyu` on separated samples;
- the exact 95% interval of a proportion and the one-sided exact binomial p against 1/2
  (scipy `binomtest`).

The script checks that every fixture reaches the outcome it is named for, so the set of
fixtures covers holds, contradicted and not shown of each claim.

Run once (values are committed): python3 make_claims_golden.py > claims_golden.json
Made with scipy 1.17.1, statsmodels 0.15.0 and numpy on CPython 3.11.
"""

import json
import sys

import numpy as np
import scipy
import statsmodels
from scipy import stats
from scipy.optimize import brentq
from statsmodels.stats.power import TTestPower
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


def effect(ma, mb):
    """d_z with its 90% interval (noncentral t inverted), the mean difference with its 90%
    t interval, and the smallest d_z detected with 80% power on these many pairs."""
    n = len(ma)
    d = ma - mb
    res = stats.ttest_rel(ma, mb)
    t = float(res.statistic)
    df = n - 1
    lo = brentq(lambda nc: stats.nct.sf(t, df, nc) - 0.05, t - 60, t + 60)
    hi = brentq(lambda nc: stats.nct.sf(t, df, nc) - 0.95, t - 60, t + 60)
    ci = res.confidence_interval(confidence_level=0.90)
    power = TTestPower()
    smallest = brentq(lambda e: power.power(e, n, ALPHA, alternative="larger") - 0.8,
                      0.01, 50, xtol=1e-14)
    return {
        "d_z": float(d.mean() / d.std(ddof=1)),
        "d_z_ci": [float(lo / np.sqrt(n)), float(hi / np.sqrt(n))],
        "mean": float(d.mean()),
        "mean_ci": [float(ci.low), float(ci.high)],
        "power_d_z": float(smallest),
    }


def paired(a, b):
    ma, mb = means(a), means(b)
    greater = stats.ttest_rel(ma, mb, alternative="greater").pvalue
    less = stats.ttest_rel(ma, mb, alternative="less").pvalue
    return ma, mb, float(greater), float(less), effect(ma, mb)


def directional(claim, name, a, b, expect, every=False):
    ma, mb, greater, less, e = paired(a, b)
    if greater < ALPHA:
        verdict, p = "holds", greater
        if every and not all(ma > mb):
            verdict = "not shown"
    elif less < ALPHA:
        verdict, p = "contradicted", less
    else:
        verdict, p = "not shown", greater
    # C2 is about all ten structures: fewer can contradict it, never show it.
    if every and len(ma) < 10 and verdict != "contradicted":
        verdict = "cannot be decided with this design"
    assert verdict == expect, (claim, name, verdict, greater, less)
    return {
        "claim": claim,
        "name": name,
        "a": a,
        "b": b,
        "p_greater": greater,
        "p_less": less,
        "effect": e,
        "verdict": verdict,
        "deciding_p": p,
        "deciding_test": "paired t",
    }


def c3(name, conv, spec, expect):
    mc, ms, better, worse, e = paired(conv, spec)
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
        "effect": e,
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
# C2 on nine structures, ahead in each: the design cannot show it.
nine_a, nine_b = runs(800)[:9], runs(0)[:9]
fixtures.append(directional("C2", "cannot be decided: nine structures", nine_a, nine_b,
                            "cannot be decided with this design", every=True))

# Constant per-structure differences: the paired t is undefined (no spread), the signed-rank
# test decides (scipy's exact p for ten positive differences: 1/1024).
# Four whole-number runs per structure, so every mean and difference is exact in binary.
base = [[float(round(x)) for x in BASE[s] + rng.normal(0, 150, 4)] for s in range(10)]
shifted = [[x + 400.0 for x in v] for v in base]
fallback = {
    "claim": "C1",
    "name": "constant differences",
    "a": shifted,
    "b": base,
    "verdict": "holds",
    "deciding_test": "Wilcoxon signed-rank",
    "deciding_p": float(stats.wilcoxon(means(shifted), means(base), alternative="greater").pvalue),
}
# Two structures: the paired test needs three.
two = {"claim": "C1", "name": "two structures", "a": runs(300)[:2], "b": runs(0)[:2],
       "verdict": "cannot be decided with this design"}

# C5 and C6 by the one-sided exact binomial test; 4 runs can never be significant.
castes = []
for claim, k, n in [("C5", 9, 10), ("C5", 5, 5), ("C5", 4, 4), ("C5", 1, 10), ("C5", 7, 10),
                    ("C6", 10, 10), ("C6", 8, 10), ("C6", 0, 6)]:
    greater = float(stats.binomtest(k, n, 0.5, alternative="greater").pvalue)
    less = float(stats.binomtest(k, n, 0.5, alternative="less").pvalue)
    significant_at_all = stats.binomtest(n, n, 0.5, alternative="greater").pvalue < ALPHA
    if greater < ALPHA:
        verdict, p = "holds", greater
    elif less < ALPHA:
        verdict, p = "contradicted", less
    elif not significant_at_all:
        verdict, p = "cannot be decided with this design", greater
    else:
        verdict, p = "not shown", greater
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.90, method="exact")
    castes.append({"claim": claim, "k": k, "n": n, "verdict": verdict, "deciding_p": p,
                   "ci90": [float(ci.low), float(ci.high)]})

# C4: separated samples of r runs give the smallest one-sided U p; the fewest r at which
# 26 alternatives and 10 structures (Holm) can reach alpha.
c4_runs = next(r for r in range(2, 201) if stats.mannwhitneyu(
    list(range(1000, 1000 + r)), list(range(r)), alternative="greater").pvalue * 260 < ALPHA)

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
            "numpy": np.__version__,
        },
        "fixtures": fixtures,
        "fallback": fallback,
        "two_structures": two,
        "castes": castes,
        "c4_runs_needed": c4_runs,
        "proportions": proportions,
    },
    sys.stdout,
    indent=1,
)
sys.stdout.write("\n")
