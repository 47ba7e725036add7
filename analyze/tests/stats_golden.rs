//! Golden tests: the statistics agree with independent packages (values in
//! `golden/stats_golden.json`, made by `golden/make_stats_golden.py` with scipy,
//! statsmodels and pingouin): 1e-9 relative for statistics, 1e-6 for p-values, except the
//! Lilliefors p-value, which both sides get from simulations (ours 50 000 samples,
//! statsmodels' a table fitted to 10 000 000 and interpolated): within 0.005 where
//! statsmodels gives p <= 0.1, 0.02 above.

use redrock_analyze::stats::{self, Alternative};
use serde_json::Value;

fn close(what: &str, got: f64, want: f64, rel: f64) {
    let scale = want.abs().max(1e-300);
    assert!(
        (got - want).abs() <= rel * scale || (got - want).abs() < 1e-300,
        "{what}: got {got}, reference {want} (relative error {:e})",
        (got - want).abs() / scale
    );
}

fn golden() -> Value {
    serde_json::from_str(include_str!("golden/stats_golden.json")).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

const ALTERNATIVES: [(&str, Alternative); 3] = [
    ("two-sided", Alternative::TwoSided),
    ("greater", Alternative::Greater),
    ("less", Alternative::Less),
];

#[test]
fn unpaired_tests_match_scipy_and_pingouin() {
    let g = golden();
    let cases = g["unpaired"].as_array().unwrap();
    assert!(cases.len() >= 8);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let (a, b) = (floats(&c["a"]), floats(&c["b"]));
        for (key, alt) in ALTERNATIVES {
            let st = stats::student_t_alt(&a, &b, alt).unwrap();
            let want = &c["student"][key];
            close(
                &format!("{name} student t"),
                st.statistic,
                f(&want["t"]),
                1e-9,
            );
            close(
                &format!("{name} student p {key}"),
                st.p_value,
                f(&want["p"]),
                1e-6,
            );
            let mw = stats::mann_whitney_u_alt(&a, &b, alt).unwrap();
            let want = &c["mann_whitney"][key];
            close(&format!("{name} U"), mw.statistic, f(&want["u"]), 1e-9);
            close(
                &format!("{name} U p {key}"),
                mw.p_value,
                f(&want["p"]),
                1e-6,
            );
        }
        let st = stats::student_t(&a, &b).unwrap();
        close(
            &format!("{name} student p"),
            st.p_value,
            f(&c["student"]["two-sided"]["p"]),
            1e-6,
        );
        let wt = stats::welch_t(&a, &b).unwrap();
        close(
            &format!("{name} welch t"),
            wt.statistic,
            f(&c["welch"]["t"]),
            1e-9,
        );
        close(
            &format!("{name} welch p"),
            wt.p_value,
            f(&c["welch"]["p"]),
            1e-6,
        );
        let h = stats::hedges_g(&a, &b).unwrap();
        close(&format!("{name} hedges g"), h.g, f(&c["hedges"]["g"]), 1e-9);
        close(
            &format!("{name} g low"),
            h.ci_low,
            f(&c["hedges"]["ci_low"]),
            1e-9,
        );
        close(
            &format!("{name} g high"),
            h.ci_high,
            f(&c["hedges"]["ci_high"]),
            1e-9,
        );
    }
}

#[test]
fn paired_tests_match_scipy_and_statsmodels() {
    let g = golden();
    let cases = g["paired"].as_array().unwrap();
    assert!(cases.len() >= 7);
    let mut regimes = [false; 2];
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let (a, b) = (floats(&c["a"]), floats(&c["b"]));
        regimes[usize::from(c["wilcoxon_exact_expected"].as_bool().unwrap())] = true;
        for (key, alt) in ALTERNATIVES {
            let t = stats::paired_t(&a, &b, alt).unwrap();
            let want = &c["paired_t"][key];
            close(
                &format!("{name} paired t"),
                t.statistic,
                f(&want["t"]),
                1e-9,
            );
            close(
                &format!("{name} paired p {key}"),
                t.p_value,
                f(&want["p"]),
                1e-6,
            );
            let w = stats::wilcoxon_signed_rank(&a, &b, alt).unwrap();
            let want = &c["wilcoxon"][key];
            close(
                &format!("{name} wilcoxon {key}"),
                w.statistic,
                f(&want["w"]),
                1e-9,
            );
            close(
                &format!("{name} wilcoxon p {key}"),
                w.p_value,
                f(&want["p"]),
                1e-6,
            );
        }
        let m = f(&c["tost"]["margin"]);
        let tost = stats::tost_paired(&a, &b, -m, m).unwrap();
        let want = &c["tost"];
        close(&format!("{name} tost p"), tost.p_value, f(&want["p"]), 1e-6);
        close(
            &format!("{name} tost t low"),
            tost.lower.statistic,
            f(&want["t_lower"]),
            1e-9,
        );
        close(
            &format!("{name} tost p low"),
            tost.lower.p_value,
            f(&want["p_lower"]),
            1e-6,
        );
        close(
            &format!("{name} tost t high"),
            tost.upper.statistic,
            f(&want["t_upper"]),
            1e-9,
        );
        close(
            &format!("{name} tost p high"),
            tost.upper.p_value,
            f(&want["p_upper"]),
            1e-6,
        );
    }
    assert_eq!(
        regimes,
        [true, true],
        "both exact and tied/approximate Wilcoxon cases"
    );
}

#[test]
fn normality_tests_match_scipy_and_statsmodels() {
    let g = golden();
    let cases = g["normality"].as_array().unwrap();
    assert!(cases.len() >= 12);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let x = floats(&c["x"]);
        let ks = stats::ks_normal(&x).unwrap();
        close(
            &format!("{name} KS D"),
            ks.statistic,
            f(&c["ks"]["d"]),
            1e-9,
        );
        close(&format!("{name} KS p"), ks.p_value, f(&c["ks"]["p"]), 1e-6);
        let sw = stats::shapiro_wilk(&x).unwrap();
        close(
            &format!("{name} W"),
            sw.statistic,
            f(&c["shapiro"]["w"]),
            1e-6,
        );
        close(
            &format!("{name} SW p"),
            sw.p_value,
            f(&c["shapiro"]["p"]),
            1e-4,
        );
        if let Some(l) = c.get("lilliefors") {
            let got = stats::lilliefors(&x).unwrap();
            close(
                &format!("{name} Lilliefors D"),
                got.statistic,
                f(&l["d"]),
                1e-9,
            );
            // statsmodels interpolates a table between tabulated sizes (alpha levels): it is
            // coarsest above 0.1, where no decision at 0.05 is near.
            let want = f(&l["p"]);
            let tolerance = if want <= 0.1 { 0.005 } else { 0.02 };
            assert!(
                (got.p_value - want).abs() < tolerance,
                "{name} Lilliefors p: got {}, statsmodels {}",
                got.p_value,
                f(&l["p"])
            );
        }
    }
}

#[test]
fn holm_matches_statsmodels() {
    let g = golden();
    for c in g["holm"].as_array().unwrap() {
        let got = stats::holm(&floats(&c["p"]));
        for (x, y) in got.iter().zip(floats(&c["adjusted"])) {
            close("holm", *x, y, 1e-12);
        }
    }
}

#[test]
fn regression_matches_scipy() {
    let g = golden();
    for c in g["regression"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let r = stats::linear_regression(&floats(&c["x"]), &floats(&c["y"])).unwrap();
        close(&format!("{name} slope"), r.slope, f(&c["slope"]), 1e-9);
        close(
            &format!("{name} intercept"),
            r.intercept,
            f(&c["intercept"]),
            1e-9,
        );
        close(&format!("{name} stderr"), r.stderr, f(&c["stderr"]), 1e-9);
        close(&format!("{name} low"), r.ci_low, f(&c["ci_low"]), 1e-9);
        close(&format!("{name} high"), r.ci_high, f(&c["ci_high"]), 1e-9);
    }
}
