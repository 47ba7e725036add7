#!/usr/bin/env python3
"""Writes learning_golden.json: fixtures for the learning verdict (analyze/src/baselines.rs),
with what an independent reader expects of each, computed by scipy and numpy:

- each fixture is nine runs (three structures, three seeds) of one NE method, each with its
  final test RRVG and its random team's, and the random-search run at the same seed, drawn
  from a seeded numpy generator around a shared per-run world effect (common random
  numbers), with delivered and evaluated shares;
- per comparison (against the random team, against random search): the one-sided paired t
  p-values in both directions (scipy `ttest_rel`), the one-sided 95% lower bound of the mean
  difference (`ttest_rel(..., alternative="greater").confidence_interval(0.95).low`), the
  mean difference and Cohen's d_z (numpy: mean over the sd with ddof 1);
- the verdict the stated rule gives with those p-values (alpha 0.05): holds when both
  comparisons' "greater" p are below alpha, contradicted when either "less" p is, at the
  ceiling when the final teams and a baseline both deliver, or both evaluate, 90% or more
  on average, else not shown.

The script checks that the fixtures reach every verdict, so the set covers them all.

Run once (values are committed): python3 make_learning_golden.py > learning_golden.json
Made with scipy 1.17.1 and numpy 2.4 on CPython 3.11.
"""

import json
import sys

import numpy as np
import scipy
from scipy import stats

ALPHA = 0.05
rng = np.random.default_rng(20261220)
WORLD = rng.normal(6000, 800, 9)
STRUCTURES = [1, 1, 1, 5, 5, 5, 9, 9, 9]
SEEDS = [11, 12, 13, 21, 22, 23, 31, 32, 33]


def team(shift, sd, delivered, evaluated):
    rrvg = [float(round(w + shift + rng.normal(0, sd))) for w in WORLD]
    return {"rrvg": rrvg, "delivered": delivered, "evaluated": evaluated}


def comparison(final, base):
    a, b = np.array(final["rrvg"]), np.array(base["rrvg"])
    greater = stats.ttest_rel(a, b, alternative="greater")
    less = stats.ttest_rel(a, b, alternative="less")
    d = a - b
    return {
        "p_greater": float(greater.pvalue),
        "p_less": float(less.pvalue),
        "mean_difference": float(d.mean()),
        "lower": float(greater.confidence_interval(0.95).low),
        "upper": float(less.confidence_interval(0.95).high),
        "d_z": float(d.mean() / d.std(ddof=1)),
    }


def verdict(final, team_, search, c_team, c_search):
    def ceiling(base):
        return (final["delivered"] >= 0.9 and base["delivered"] >= 0.9) or (
            final["evaluated"] >= 0.9 and base["evaluated"] >= 0.9)
    if ceiling(team_) or ceiling(search):
        return "at the ceiling"
    if c_team["p_greater"] < ALPHA and c_search["p_greater"] < ALPHA:
        return "holds"
    if c_team["p_less"] < ALPHA or c_search["p_less"] < ALPHA:
        return "contradicted"
    return "not shown"


def fixture(name, final, team_, search, expect):
    c_team, c_search = comparison(final, team_), comparison(final, search)
    v = verdict(final, team_, search, c_team, c_search)
    if v != expect:
        sys.exit(f"{name}: the rule gives {v!r}, the fixture is meant for {expect!r}")
    return {"name": name, "structures": STRUCTURES, "seeds": SEEDS, "final": final,
            "random_team": team_, "random_search": search, "against_random_team": c_team,
            "against_random_search": c_search, "verdict": v}


fixtures = [
    # Far above the random team and above random search: holds.
    fixture("learns", team(900, 300, 0.5, 0.6), team(-2500, 600, 0.2, 0.3),
            team(0, 300, 0.45, 0.55), "holds"),
    # Above the random team, level with random search: not shown.
    fixture("no_better_than_search", team(50, 400, 0.5, 0.6), team(-2500, 600, 0.2, 0.3),
            team(0, 400, 0.5, 0.6), "not shown"),
    # Below random search: contradicted.
    fixture("worse_than_search", team(-900, 300, 0.4, 0.5), team(-2500, 600, 0.2, 0.3),
            team(0, 300, 0.5, 0.6), "contradicted"),
    # Above both, but the final teams and random search evaluate 96% and 93% of the supply.
    fixture("used_up", team(400, 200, 0.7, 0.96), team(-2500, 600, 0.2, 0.3),
            team(0, 200, 0.68, 0.93), "at the ceiling"),
]
json.dump({"scipy": scipy.__version__, "numpy": np.__version__, "alpha": ALPHA,
           "fixtures": fixtures}, sys.stdout, indent=1)
print()
