//! What a design can detect, against scipy and statsmodels (`golden/power_golden.json`,
//! made by `golden/make_power_golden.py`): the noncentral t's tail, the one-sided paired
//! t's power and smallest detectable `d_z` at 80%, the 90% interval of `d_z`, and the smallest
//! share the one-sided exact binomial test detects.

use redrock_analyze::stats;
use serde_json::Value;

fn golden() -> Value {
    serde_json::from_str(include_str!("golden/power_golden.json")).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol * want.abs().max(1.0),
        "{what}: got {got}, reference {want}"
    );
}

#[test]
fn noncentral_t_and_power_agree_with_scipy_and_statsmodels() {
    let g = golden();
    for c in g["nct_sf"].as_array().unwrap() {
        let got = stats::nct_sf(f(&c["t"]), f(&c["df"]), f(&c["nc"]));
        close(&format!("nct.sf {c}"), got, f(&c["sf"]), 1e-8);
    }
    for c in g["power"].as_array().unwrap() {
        let n = c["n"].as_u64().unwrap() as usize;
        let got = stats::paired_t_power(n, f(&c["d_z"]), 0.05);
        close(&format!("power {c}"), got, f(&c["power"]), 1e-8);
    }
    for c in g["min_detectable_d_z"].as_array().unwrap() {
        let n = c["n"].as_u64().unwrap() as usize;
        let got = stats::min_detectable_d_z(n, 0.05, 0.8).unwrap();
        close(&format!("solve_power n = {n}"), got, f(&c["d_z"]), 1e-6);
    }
    assert_eq!(stats::min_detectable_d_z(1, 0.05, 0.8), None);
}

#[test]
fn d_z_intervals_and_binomial_shares_agree_with_scipy() {
    let g = golden();
    for c in g["d_z_interval"].as_array().unwrap() {
        let n = c["n"].as_u64().unwrap() as usize;
        let (d, lo, hi) = stats::d_z_interval(f(&c["t"]), n, 0.90);
        let want = c["d_z"].as_array().unwrap();
        close(&format!("d_z {c}"), d, f(&want[0]), 1e-12);
        close(&format!("low {c}"), lo, f(&want[1]), 1e-6);
        close(&format!("high {c}"), hi, f(&want[2]), 1e-6);
    }
    for c in g["binomial_min_share"].as_array().unwrap() {
        let n = c["n"].as_u64().unwrap() as usize;
        let got = stats::binomial_min_share(n, 0.05, 0.8);
        match c["share"].as_f64() {
            None => assert_eq!(got, None, "n = {n}: no count is significant"),
            Some(want) => close(&format!("share n = {n}"), got.unwrap(), want, 1e-7),
        }
    }
}
