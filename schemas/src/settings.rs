//! Settings added to the configuration after runs were first recorded.
//!
//! A recorded configuration (a run's `/run` topic, an `experiment.toml`) written by an older
//! build lacks them; it ran with the value every build before the setting had, whatever
//! today's default is. The simulator fills them in when it rebuilds or resumes such a run,
//! the analyzer when it names or compares configurations, from this one table.

/// `(section, key, value before the setting existed)`, the value as TOML text.
///
/// `structure_sigma_scale` came with the calibration (the structure table as written, 1);
/// `model.discovery` came with the second reading of section 8.2 (the split reading,
/// `activities`); `motor_outputs`, `cone_selection` and `mutation_distribution` came with
/// the exhaustion-and-baselines issue (the raw sigmoids, selection inside each slot, the
/// Cauchy burst); `detection.max_altitude_voxels` with the recalibration's mechanics (every
/// altitude); `evolution.burst` with ESP's burst mutation (off: no run before it re-seeded a
/// population), and its two parameters with ESP's values (which an `off` run never reads).
pub const ADDED_SETTINGS: [(&str, &str, &str); 9] = [
    ("world", "structure_sigma_scale", "1.0"),
    ("model", "discovery", "\"activities\""),
    ("evolution", "motor_outputs", "\"raw\""),
    ("evolution", "cone_selection", "\"slot\""),
    ("evolution", "mutation_distribution", "\"cauchy\""),
    ("detection", "max_altitude_voxels", "4096"),
    ("evolution", "burst", "\"off\""),
    ("evolution", "burst_stagnation_generations", "20"),
    ("evolution", "burst_cauchy_scale", "0.3"),
];
