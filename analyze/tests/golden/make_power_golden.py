#!/usr/bin/env python3
"""Writes power_golden.json: what a design can detect, computed by scipy and statsmodels,
never by a transcription of redrock's formulas:

- scipy `nct.sf(t, df, nc)`: the noncentral t's upper tail;
- statsmodels `TTestPower().power(effect_size, nobs, alpha, alternative="larger")`: the
  one-sided paired (one-sample) t's power, and the smallest d_z it detects at 80% by
  `brentq` on that power at xtol 1e-14 (`solve_power`'s own tolerance leaves its answer
  1e-6 from the root: its power there is 0.8 + 1.3e-6 at n = 10);
- the 90% interval of Cohen's d_z from a paired t statistic, by inverting scipy's `nct`
  with `brentq` (the nc whose distribution puts t at its 5% and 95% tails, over sqrt n);
- the smallest share the one-sided exact binomial test against 1/2 (scipy `binomtest`)
  detects with 80% power, by `brentq` on scipy's `binom.sf` at the critical count.

Run once (values are committed): python3 make_power_golden.py > power_golden.json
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

ALPHA = 0.05
power = TTestPower()

nct = [{"t": t, "df": df, "nc": nc, "sf": float(stats.nct.sf(t, df, nc))}
       for t, df, nc in [(2.0, 2, 1.0), (1.833, 9, 2.5), (-0.7, 4, 0.3), (3.5, 26, 5.0),
                         (0.0, 1, 0.0), (6.314, 1, 8.0), (1.7, 59, -0.5)]]
powers = [{"n": n, "d_z": d, "power": float(power.power(d, n, ALPHA, alternative="larger"))}
          for n, d in [(3, 1.0), (5, 0.8), (9, 0.5), (10, 1.2), (27, 0.3)]]
detectable = [{"n": n, "d_z": float(brentq(
    lambda d: power.power(d, n, ALPHA, alternative="larger") - 0.8, 0.01, 20, xtol=1e-14))}
    for n in [3, 5, 9, 10, 15, 27]]


def d_z_interval(t, n, level=0.90):
    df = n - 1
    tail = (1 - level) / 2
    lo = brentq(lambda nc: stats.nct.sf(t, df, nc) - tail, t - 60, t + 60)
    hi = brentq(lambda nc: stats.nct.sf(t, df, nc) - (1 - tail), t - 60, t + 60)
    return [float(t / np.sqrt(n)), float(lo / np.sqrt(n)), float(hi / np.sqrt(n))]


intervals = [{"t": t, "n": n, "d_z": d_z_interval(t, n)} for t, n in
             [(2.5, 10), (-1.1, 10), (4.0, 3), (0.3, 27), (7.5, 9)]]


def binomial_share(n):
    ks = [k for k in range(n + 1) if stats.binomtest(k, n, 0.5, alternative="greater").pvalue < ALPHA]
    if not ks:
        return None
    k = min(ks)
    return float(brentq(lambda p: stats.binom.sf(k - 1, n, p) - 0.8, 0.5, 1.0 - 1e-12))


binomial = [{"n": n, "share": binomial_share(n)} for n in [4, 5, 6, 9, 20]]
json.dump({"scipy": scipy.__version__, "statsmodels": statsmodels.__version__,
           "nct_sf": nct, "power": powers, "min_detectable_d_z": detectable,
           "d_z_interval": intervals, "binomial_min_share": binomial}, sys.stdout, indent=1)
print()
