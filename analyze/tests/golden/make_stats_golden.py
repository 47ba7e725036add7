#!/usr/bin/env python3
"""Writes stats_golden.json: expected values of redrock-analyze's statistics, from scipy.

Run once (values are committed): python3 make_stats_golden.py > stats_golden.json
Made with scipy 1.14.1 and numpy on CPython 3.11.
"""

import json
import sys

import numpy as np
import scipy
from scipy import stats

# Table 8 and 9 per-structure means (shared/spec/paper-results.csv).
SPEC = [2846, 2923, 3178, 3197, 3313, 3218, 3507, 3636, 3412, 3313]
NONSPEC = [2124, 2103, 2723, 2501, 2414, 2115, 2470, 2538, 2475, 2397]
CONV = [2874, 3338, 3218, 3040, 3988, 3956, 3633, 3466, 3525, 2971]
CONE = [4290, 4229, 4189, 4394, 4511, 4898, 4658, 4907, 4602, 4638]

rng = np.random.default_rng(20261213)
cases = [
    ("paper_specialized_vs_conventional", SPEC, CONV),
    ("paper_specialized_vs_nonspecialized", SPEC, NONSPEC),
    ("paper_cone_vs_conventional", CONE, CONV),
    ("small_exact_mwu", [1.5, 3.2, 4.8, 2.2, 9.1], [0.4, 2.9, 5.5, 7.7, 6.1, 8.8, 3.3]),
    ("ties_asymptotic_mwu", [1, 2, 2, 3, 3, 3, 4, 5, 6, 7], [2, 3, 4, 4, 5, 5, 6, 8, 9, 9, 10]),
    ("normal_20_vs_30", list(rng.normal(100, 15, 20)), list(rng.normal(110, 25, 30))),
    ("skewed_12_vs_9", list(rng.exponential(2.0, 12)), list(rng.exponential(3.0, 9))),
]


def hedges(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    na, nb = len(a), len(b)
    df = na + nb - 2
    sp = np.sqrt(((na - 1) * a.var(ddof=1) + (nb - 1) * b.var(ddof=1)) / df)
    j = 1 - 3 / (4 * df - 1)
    g = j * (a.mean() - b.mean()) / sp
    se = np.sqrt((na + nb) / (na * nb) + g * g / (2 * (na + nb)))
    z = stats.norm.ppf(0.975)
    return {"g": g, "ci_low": g - z * se, "ci_high": g + z * se}


out = {"scipy": scipy.__version__, "cases": []}
for name, a, b in cases:
    a = [float(x) for x in a]
    b = [float(x) for x in b]
    st = stats.ttest_ind(a, b)
    wt = stats.ttest_ind(a, b, equal_var=False)
    mw = stats.mannwhitneyu(a, b, alternative="two-sided")
    ks = stats.kstest(a, "norm", args=(np.mean(a), np.std(a, ddof=1)))
    out["cases"].append({
        "name": name,
        "a": a,
        "b": b,
        "student": {"t": float(st.statistic), "p": float(st.pvalue)},
        "welch": {"t": float(wt.statistic), "p": float(wt.pvalue)},
        "mann_whitney": {"u": float(mw.statistic), "p": float(mw.pvalue)},
        "ks_a": {"d": float(ks.statistic), "p": float(ks.pvalue)},
        "hedges": {k: float(v) for k, v in hedges(a, b).items()},
    })
json.dump(out, sys.stdout, indent=1)
print()
