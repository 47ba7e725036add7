//! Tests of the status and its estimates on hand-built observations.

use std::time::Duration;

use super::render::figure;
use super::*;

fn obs(
    method: Method,
    state: RunState,
    work: (u64, u64),
    times: Option<(u64, u64)>,
) -> RunObservation {
    let t = |s: u64| SystemTime::UNIX_EPOCH + Duration::from_secs(1_000_000 + s);
    RunObservation {
        method,
        state,
        work_total_agent_steps: work.0,
        work_done_agent_steps: work.1,
        created: times.map(|(c, _)| t(c)),
        modified: times.map(|(_, m)| t(m)),
        earlier_seconds: 0.0,
        threads: 1,
    }
}

#[test]
fn estimate_from_run_durations() {
    use Method::{Cone, Conventional, Heuristic};
    use RunState::{Done, Missing, Partial};
    let runs = [
        // Two heuristic runs of 1e6 agent-steps, 10 s each, one after the other.
        obs(Heuristic, Done, (1_000_000, 1_000_000), Some((0, 10))),
        obs(Heuristic, Done, (1_000_000, 1_000_000), Some((10, 20))),
        obs(Heuristic, Missing, (1_000_000, 0), None),
        // Conventional: 4e6 in 80 s, alongside.
        obs(Conventional, Done, (4_000_000, 4_000_000), Some((0, 80))),
        // CONE: a quarter done in 30 s so far; no finished CONE run, so the rate is
        // conventional's (20 core-s per million).
        obs(Cone, Partial, (4_000_000, 1_000_000), Some((20, 50))),
        obs(Cone, Missing, (4_000_000, 0), None),
    ];
    let e = estimate(&runs, None);
    assert_eq!(e.timed_runs, 4);
    // Spent: 10 + 10 + 80 + 30 = 130 core-s.
    assert!((e.core_hours_spent.unwrap() - 130.0 / 3600.0).abs() < 1e-12);
    assert!((e.rates["heuristic"].core_seconds_per_million_agent_steps - 10.0).abs() < 1e-9);
    assert_eq!(e.rates["cone"].measured_on, "conventional");
    assert!((e.rates["cone"].core_seconds_per_million_agent_steps - 20.0).abs() < 1e-9);
    assert!(!e.rates.contains_key("conventional"), "no work left there");
    // Left: 1e6 heuristic at 10 + (3e6 + 4e6) CONE at 20 = 150 core-s.
    assert!((e.core_hours_left.unwrap() - 150.0 / 3600.0).abs() < 1e-12);
    // 130 core-s over 80 s of wall time: 1.625 cores; 150 / 1.625 s left.
    assert!((e.cores.unwrap() - 1.625).abs() < 1e-12);
    assert_eq!(e.cores_window_seconds, Some(80.0));
    assert!((e.wall_seconds_left.unwrap() - 150.0 / 1.625).abs() < 1e-9);
}

/// A resumed run's file was made again when it resumed: its rate counts the time before.
/// Killed after 300 s, resumed, done 100 s later: 4e6 agent-steps in 400 s is 100 core-s
/// per million, not the 25 its last file alone gives.
#[test]
fn a_resumed_run_counts_its_earlier_segments() {
    use RunState::{Done, Missing};
    let mut resumed = obs(Method::Cone, Done, (4_000_000, 4_000_000), Some((300, 400)));
    resumed.earlier_seconds = 300.0;
    let runs = [resumed, obs(Method::Cone, Missing, (4_000_000, 0), None)];
    let e = estimate(&runs, None);
    assert!((e.rates["cone"].core_seconds_per_million_agent_steps - 100.0).abs() < 1e-9);
    assert!((e.core_hours_spent.unwrap() - 400.0 / 3600.0).abs() < 1e-12);
    assert!((e.core_hours_left.unwrap() - 400.0 / 3600.0).abs() < 1e-12);
}

#[test]
fn cores_are_measured_over_the_last_hour_of_activity() {
    use RunState::{Done, Missing};
    let day = 86_400;
    let runs = [
        // Yesterday, one run of 2 h on one core.
        obs(Method::Cone, Done, (4, 4), Some((0, 7200))),
        // Today (a resubmission), 3 runs side by side for the last 30 min, and one that
        // started 90 min ago (only its last hour counts).
        obs(Method::Cone, Done, (4, 4), Some((day, day + 1800))),
        obs(Method::Cone, Done, (4, 4), Some((day, day + 1800))),
        obs(Method::Cone, Done, (4, 4), Some((day, day + 1800))),
        obs(Method::Cone, Done, (4, 4), Some((day - 3600, day + 1800))),
        obs(Method::Cone, Missing, (4, 0), None),
    ];
    let e = estimate(&runs, None);
    assert_eq!(e.cores_window_seconds, Some(3600.0));
    // One run left: 4 agent-steps at 18 000 core-s per 20 finished ones is 3600 s on one
    // core, more than 3600 core-s over 2.5 cores.
    assert!(
        (e.wall_seconds_left.unwrap() - 3600.0).abs() < 1e-6,
        "{e:?}"
    );
    // Busy in [day - 1800, day + 1800]: 3 x 1800 + 3600 = 9000 core-s over 3600 s.
    assert!((e.cores.unwrap() - 2.5).abs() < 1e-9, "{e:?}");
}

#[test]
fn estimate_falls_back_without_creation_times() {
    use RunState::{Done, Missing, Partial};
    let mut runs = vec![
        obs(
            Method::Heuristic,
            Done,
            (3_000_000, 3_000_000),
            Some((0, 60)),
        ),
        obs(
            Method::Conventional,
            Partial,
            (4_000_000, 1_000_000),
            Some((0, 60)),
        ),
        obs(Method::Heuristic, Missing, (2_000_000, 0), None),
    ];
    for r in &mut runs {
        r.created = None;
    }
    // 4e6 agent-steps in the 60 s since experiment.toml: 5e6 left take 75 s.
    let e = estimate(&runs, runs[0].modified.map(|m| m - Duration::from_mins(1)));
    assert_eq!(e.core_hours_spent, None);
    assert_eq!(e.core_hours_left, None);
    assert!((e.wall_seconds_left.unwrap() - 75.0).abs() < 1e-9, "{e:?}");
    // Copied files (created after their preserved modification time) are not timed.
    let copied = [obs(Method::Heuristic, Done, (1, 1), Some((50, 10)))];
    assert_eq!(estimate(&copied, None).timed_runs, 0);
}

#[test]
fn estimate_without_finished_runs_uses_partial_ne_progress() {
    let runs = [
        obs(
            Method::Cone,
            RunState::Partial,
            (4_000_000, 2_000_000),
            Some((0, 40)),
        ),
        obs(Method::Heuristic, RunState::Missing, (1_000_000, 0), None),
    ];
    let e = estimate(&runs, None);
    // 20 core-s per million from the partial run, for both methods.
    assert_eq!(e.rates["heuristic"].measured_on, "partial");
    assert!((e.core_hours_left.unwrap() - (2.0 * 20.0 + 20.0) / 3600.0).abs() < 1e-12);
    // Nothing at all yet: unknown, not zero.
    let none = [obs(Method::Cone, RunState::Missing, (4, 0), None)];
    let e = estimate(&none, None);
    assert_eq!((e.core_hours_left, e.wall_seconds_left), (None, None));
}

#[test]
fn durations_for_people() {
    assert_eq!(human_duration(44.6), "45 s");
    assert_eq!(human_duration(725.0), "12 min 5 s");
    assert_eq!(
        human_duration(3.0 * 3600.0 + 20.0 * 60.0 + 29.0),
        "3 h 20 min"
    );
    assert_eq!(human_duration(2.0 * 86_400.0 + 4.0 * 3600.0), "2 d 4 h");
    assert_eq!(figure(0.0), "0");
    assert_eq!(figure(213.456), "213.46");
    assert_eq!(figure(0.012_34), "0.0123");
    assert_eq!(figure(0.000_007_1), "7.10e-6");
}

/// A run on 4 threads spends 4 core-seconds per wall second: its rate, the time spent and
/// the cores in use count them, and the wall time left is the core time over the cores
/// (at least the longest run left over its threads).
#[test]
fn a_run_on_several_threads_counts_their_cores() {
    use RunState::{Done, Missing, Partial};
    let mut done = obs(
        Method::Conventional,
        Done,
        (4_000_000, 4_000_000),
        Some((0, 100)),
    );
    done.threads = 4;
    let mut partial = obs(
        Method::Conventional,
        Partial,
        (4_000_000, 2_000_000),
        Some((0, 50)),
    );
    partial.threads = 4;
    let runs = [
        done,
        partial,
        obs(Method::Conventional, Missing, (4_000_000, 0), None),
    ];
    let e = estimate(&runs, None);
    // 400 core-s for 4e6 agent-steps: 100 core-s per million.
    let rate = e.rates["conventional"].core_seconds_per_million_agent_steps;
    assert!((rate - 100.0).abs() < 1e-9, "{rate}");
    // Spent: 100 s x 4 + 50 s x 4.
    assert!((e.core_hours_spent.unwrap() - 600.0 / 3600.0).abs() < 1e-12);
    // Left: 2e6 + 4e6 at 100 core-s per million.
    assert!((e.core_hours_left.unwrap() - 600.0 / 3600.0).abs() < 1e-12);
    // Busy over the 100 s: (100 + 50) x 4 core-s, 6 cores.
    assert!((e.cores.unwrap() - 6.0).abs() < 1e-12);
    // 600 core-s over 6 cores is 100 s; the missing run alone is 400 core-s on 4 threads,
    // 100 s too.
    assert!((e.wall_seconds_left.unwrap() - 100.0).abs() < 1e-9);
}
