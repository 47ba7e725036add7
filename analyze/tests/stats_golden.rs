//! Golden tests: the statistics agree with scipy (values in `golden/stats_golden.json`,
//! made by `golden/make_stats_golden.py` with scipy 1.14.1) to 1e-9 relative for
//! statistics and 1e-6 for p-values.

use redrock_analyze::stats;

fn close(what: &str, got: f64, want: f64, rel: f64) {
    let scale = want.abs().max(1e-300);
    assert!(
        (got - want).abs() <= rel * scale || (got - want).abs() < 1e-300,
        "{what}: got {got}, scipy {want} (relative error {:e})",
        (got - want).abs() / scale
    );
}

#[test]
fn statistics_match_scipy() {
    let text = include_str!("golden/stats_golden.json");
    let golden: serde_json::Value = serde_json::from_str(text).unwrap();
    let cases = golden["cases"].as_array().unwrap();
    assert!(cases.len() >= 7);
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let a: Vec<f64> = c["a"].as_array().unwrap().iter().map(f).collect();
        let b: Vec<f64> = c["b"].as_array().unwrap().iter().map(f).collect();
        let st = stats::student_t(&a, &b).unwrap();
        close(
            &format!("{name} student t"),
            st.statistic,
            f(&c["student"]["t"]),
            1e-9,
        );
        close(
            &format!("{name} student p"),
            st.p_value,
            f(&c["student"]["p"]),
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
        let mw = stats::mann_whitney_u(&a, &b).unwrap();
        close(
            &format!("{name} U"),
            mw.statistic,
            f(&c["mann_whitney"]["u"]),
            1e-9,
        );
        close(
            &format!("{name} U p"),
            mw.p_value,
            f(&c["mann_whitney"]["p"]),
            1e-6,
        );
        let ks = stats::ks_normal(&a).unwrap();
        close(
            &format!("{name} KS D"),
            ks.statistic,
            f(&c["ks_a"]["d"]),
            1e-9,
        );
        close(
            &format!("{name} KS p"),
            ks.p_value,
            f(&c["ks_a"]["p"]),
            1e-6,
        );
        let g = stats::hedges_g(&a, &b).unwrap();
        close(&format!("{name} g"), g.g, f(&c["hedges"]["g"]), 1e-9);
        close(
            &format!("{name} g low"),
            g.ci_low,
            f(&c["hedges"]["ci_low"]),
            1e-9,
        );
        close(
            &format!("{name} g high"),
            g.ci_high,
            f(&c["hedges"]["ci_high"]),
            1e-9,
        );
    }
}

#[test]
fn paper_section_10_check() {
    // The paper's P = 0.32 for specialized heuristic vs conventional NE (t = -1.013).
    let golden: serde_json::Value =
        serde_json::from_str(include_str!("golden/stats_golden.json")).unwrap();
    let c = &golden["cases"][0];
    assert_eq!(c["name"], "paper_specialized_vs_conventional");
    let v = |k: &str| {
        c[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect::<Vec<_>>()
    };
    let t = stats::student_t(&v("a"), &v("b")).unwrap();
    assert!((t.statistic + 1.013).abs() < 5e-4, "{t:?}");
    assert!((t.p_value - 0.324).abs() < 5e-4, "{t:?}");
    assert!((t.df - 18.0).abs() < f64::EPSILON);
}
