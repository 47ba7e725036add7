#!/usr/bin/env python3
"""Writes stats_golden.json: expected values of redrock-analyze's statistics, computed by
independent packages, never by a transcription of redrock's own formulas:

- scipy: Student, Welch and paired t (two- and one-sided), Mann-Whitney U, Wilcoxon
  signed-rank, the plain Kolmogorov-Smirnov test with the sample's own mean and sd,
  Shapiro-Wilk;
- statsmodels: Lilliefors (`lilliefors`, p-values from its table), paired TOST
  (`ttost_paired`), Holm's correction (`multipletests`);
- pingouin: Hedges' g and its 95% interval (`compute_effsize`, `compute_esci`).

Run once (values are committed): python3 make_stats_golden.py > stats_golden.json
Made with scipy 1.17.1, statsmodels 0.15.0, pingouin 0.7.0 and numpy on CPython 3.11.
"""

import json
import sys

import numpy as np
import pingouin
import scipy
import statsmodels
from scipy import stats
from statsmodels.stats.diagnostic import lilliefors
from statsmodels.stats.multitest import multipletests
from statsmodels.stats.weightstats import ttost_paired

# Table 8 and 9 per-structure means (shared/spec/paper-results.csv).
SPEC = [2846, 2923, 3178, 3197, 3313, 3218, 3507, 3636, 3412, 3313]
NONSPEC = [2124, 2103, 2723, 2501, 2414, 2115, 2470, 2538, 2475, 2397]
CONV = [2874, 3338, 3218, 3040, 3988, 3956, 3633, 3466, 3525, 2971]
CONE = [4290, 4229, 4189, 4394, 4511, 4898, 4658, 4907, 4602, 4638]

rng = np.random.default_rng(20261214)
unpaired = [
    ("paper_specialized_vs_conventional", SPEC, CONV),
    ("paper_specialized_vs_nonspecialized", SPEC, NONSPEC),
    ("paper_cone_vs_conventional", CONE, CONV),
    ("small_exact_mwu", [1.5, 3.2, 4.8, 2.2, 9.1], [0.4, 2.9, 5.5, 7.7, 6.1, 8.8, 3.3]),
    ("ties_asymptotic_mwu", [1, 2, 2, 3, 3, 3, 4, 5, 6, 7], [2, 3, 4, 4, 5, 5, 6, 8, 9, 9, 10]),
    ("normal_20_vs_30", list(rng.normal(100, 15, 20)), list(rng.normal(110, 25, 30))),
    ("skewed_12_vs_9", list(rng.exponential(2.0, 12)), list(rng.exponential(3.0, 9))),
    ("large_exact_mwu_8_vs_20", list(rng.normal(0, 1, 8)), list(rng.normal(0.8, 1, 20))),
]
# Paired: the paper's sets by structure, and synthetic pairs for both Wilcoxon regimes.
base = rng.normal(3000, 400, 10)
paired = [
    ("paper_spec_vs_nonspec_by_structure", SPEC, NONSPEC),
    ("paper_cone_vs_conv_by_structure", CONE, CONV),
    ("paper_conv_vs_spec_by_structure", CONV, SPEC),
    ("near_equal_10", list(base + rng.normal(0, 30, 10)), list(base + rng.normal(10, 30, 10))),
    ("exact_wilcoxon_15", list(rng.normal(1, 1, 15)), list(rng.normal(0, 1, 15))),
    ("ties_and_zero_wilcoxon", [5, 6, 7, 7, 8, 9, 10, 4, 3, 6, 6],
     [4, 5, 6, 6, 8, 7, 7, 5, 1, 5, 5]),
    ("approx_wilcoxon_60", list(rng.normal(0.3, 1, 60)), list(rng.normal(0, 1, 60))),
]
normality = [
    ("paper_specialized", SPEC),
    ("paper_nonspecialized", NONSPEC),
    ("paper_conventional", CONV),
    ("paper_cone", CONE),
    ("n3", [1.0, 2.0, 4.0]),
    ("n5", [2.1, 3.4, 1.9, 5.6, 2.8]),
    ("n8_skewed", list(rng.exponential(1.0, 8))),
    ("n11", list(rng.normal(5, 2, 11))),
    ("n12_uniform", list(rng.uniform(0, 1, 12))),
    ("n30_normal", list(rng.normal(0, 1, 30))),
    ("n50_lognormal", list(rng.lognormal(0, 0.6, 50))),
    ("skewed_10", [1.0, 1.1, 1.2, 1.3, 1.5, 1.7, 2.0, 2.6, 3.9, 7.5]),
]
regressions = [
    ("learning_curve", [0, 0, 0, 2, 2, 2, 4, 4, 4, 6, 6, 6],
     [5100, 5300, 4900, 5600, 5500, 5900, 6100, 5800, 6300, 6200, 6500, 6400]),
    ("flat_noisy", list(range(20)), list(rng.normal(100, 10, 20))),
]
holm_cases = [
    [0.04, 0.01, 0.30, 0.02],
    [0.001, 0.2, 0.03, 0.04, 0.5, 0.011, 0.9, 0.0001, 0.07, 0.02],
    [0.9, 0.8],
]


def f(x):
    return [float(v) for v in x]


def t_all(fn, a, b, **kw):
    return {alt: {"t": float(r.statistic), "p": float(r.pvalue)}
            for alt in ("two-sided", "greater", "less")
            for r in [fn(a, b, alternative=alt, **kw)]}


out = {"scipy": scipy.__version__, "statsmodels": statsmodels.__version__,
       "pingouin": pingouin.__version__, "unpaired": [], "paired": [], "normality": [],
       "holm": [], "regression": []}
for name, a, b in unpaired:
    a, b = f(a), f(b)
    g = pingouin.compute_effsize(a, b, eftype="hedges")
    ci = pingouin.compute_esci(g, nx=len(a), ny=len(b), eftype="hedges", decimals=12)
    out["unpaired"].append({
        "name": name, "a": a, "b": b,
        "student": t_all(stats.ttest_ind, a, b),
        "welch": {"t": float(stats.ttest_ind(a, b, equal_var=False).statistic),
                  "p": float(stats.ttest_ind(a, b, equal_var=False).pvalue)},
        "mann_whitney": {alt: {"u": float(r.statistic), "p": float(r.pvalue)}
                         for alt in ("two-sided", "greater", "less")
                         for r in [stats.mannwhitneyu(a, b, alternative=alt)]},
        "hedges": {"g": float(g), "ci_low": float(ci[0]), "ci_high": float(ci[1])},
    })
for name, a, b in paired:
    a, b = f(a), f(b)
    d = np.asarray(a) - np.asarray(b)
    margin = float(0.1 * np.mean(b))
    p_tost, lower, upper = ttost_paired(np.asarray(a), np.asarray(b), -margin, margin)
    out["paired"].append({
        "name": name, "a": a, "b": b,
        "paired_t": t_all(stats.ttest_rel, a, b),
        "wilcoxon": {alt: {"w": float(r.statistic), "p": float(r.pvalue)}
                     for alt in ("two-sided", "greater", "less")
                     for r in [stats.wilcoxon(a, b, zero_method="wilcox", correction=False,
                                              alternative=alt, method="auto")]},
        "wilcoxon_exact_expected": bool(len(d[d != 0]) <= 50
                                        and len(np.unique(np.abs(d[d != 0])))
                                        == len(d[d != 0])),
        "tost": {"margin": margin, "p": float(p_tost), "t_lower": float(lower[0]),
                 "p_lower": float(lower[1]), "t_upper": float(upper[0]),
                 "p_upper": float(upper[1])},
    })
for name, x in normality:
    x = f(x)
    ks = stats.kstest(x, "norm", args=(np.mean(x), np.std(x, ddof=1)))
    sw = stats.shapiro(x)
    entry = {"name": name, "x": x,
             "ks": {"d": float(ks.statistic), "p": float(ks.pvalue)},
             "shapiro": {"w": float(sw.statistic), "p": float(sw.pvalue)}}
    if len(x) >= 4:
        d, p = lilliefors(x, dist="norm", pvalmethod="table")
        entry["lilliefors"] = {"d": float(d), "p": float(p)}
    out["normality"].append(entry)
for name, x, y in regressions:
    r = stats.linregress(f(x), f(y))
    crit = stats.t.ppf(0.975, len(x) - 2)
    out["regression"].append({"name": name, "x": f(x), "y": f(y), "slope": float(r.slope),
                              "intercept": float(r.intercept), "stderr": float(r.stderr),
                              "ci_low": float(r.slope - crit * r.stderr),
                              "ci_high": float(r.slope + crit * r.stderr)})
for p in holm_cases:
    out["holm"].append({"p": p, "adjusted": f(multipletests(p, method="holm")[1])})
json.dump(out, sys.stdout, indent=1)
print()
