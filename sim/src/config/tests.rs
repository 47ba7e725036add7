//! Tests of loading, overriding and validating configurations.

use super::*;

#[test]
fn uncalibrated_is_the_shipped_file_and_differs_in_the_four_calibrated_keys() {
    let file = include_str!("../../../configs/uncalibrated.toml");
    assert_eq!(Config::from_toml_str(file).unwrap(), Config::uncalibrated());
    let (old, new) = (Config::uncalibrated(), Config::default());
    assert_ne!(old.world, new.world);
    assert_ne!(old.heuristic, new.heuristic);
    assert_eq!(
        (old.agents, old.evolution, old.detection),
        (new.agents, new.evolution, new.detection)
    );
}

/// `configs/calibrated-1.toml` names the first calibration's point, which by its rule is the
/// defaults: read with today's defaults for the rest, it is `Config::default()`, and each
/// value it names is one the calibration fitted (it differs from the uncalibrated file, or
/// is a reading the calibration chose between). `configs/calibrated.toml`, the defaults'
/// calibrated point, is the same file.
#[test]
fn calibrated_is_the_shipped_file_and_the_defaults() {
    let file = include_str!("../../../configs/calibrated-1.toml");
    assert_eq!(include_str!("../../../configs/calibrated.toml"), file);
    assert_eq!(Config::from_toml_str(file).unwrap(), Config::default());
    let named: toml::Table = toml::from_str(file).unwrap();
    let fitted = [
        "world.valued_rocks",
        "world.structure_sigma_scale",
        "world.lander_voxels",
        "heuristic.fov_voxels",
        "model.discovery",
        "detection.false_positives",
    ];
    for (section, table) in &named {
        for key in table.as_table().unwrap().keys() {
            let k = format!("{section}.{key}");
            assert!(
                fitted.contains(&k.as_str()),
                "{k} is not a calibrated setting"
            );
        }
    }
}

#[test]
fn a_recorded_config_without_an_added_setting_ran_with_the_value_before_it() {
    let mut old = Config::default().to_toml();
    old = old
        .lines()
        .filter(|l| !l.starts_with("structure_sigma_scale") && !l.starts_with("discovery"))
        .collect::<Vec<_>>()
        .join("\n");
    let c = Config::from_recorded_toml(&old).unwrap();
    assert!((c.world.structure_sigma_scale - 1.0).abs() < f64::EPSILON);
    assert_eq!(c.model.discovery, Discovery::Activities);
    // A config that names them keeps its own values.
    let c = Config::from_recorded_toml(&Config::default().to_toml()).unwrap();
    assert_eq!(c, Config::default());
}

#[test]
fn defaults_are_valid_and_round_trip() {
    let c = Config::default();
    c.validate().unwrap();
    let back = Config::from_toml_str(&c.to_toml()).unwrap();
    assert_eq!(c, back);
    assert_eq!(c.world.structure_sigmas_voxels.len(), 10);
    assert!((c.world.structure_sigmas_voxels[1] - 100.0).abs() < 1e-9);
    assert!((c.world.structure_sigmas_voxels[9] - 6.0).abs() < 1e-3);
}

#[test]
fn set_overrides_and_rejects() {
    let mut c = Config::default();
    c.set("agents.comm_range_voxels=50").unwrap();
    assert!((c.agents.comm_range_voxels - 50.0).abs() < f64::EPSILON);
    c.set("credit.mode=group").unwrap();
    assert_eq!(c.credit.mode, CreditMode::Group);
    c.set("detection.false_positives=false").unwrap();
    assert!(!c.detection.false_positives);
    c.set("world.lander_voxels=[10, 10, 0]").unwrap();
    assert_eq!(c.world.lander_voxels, [10, 10, 0]);
    assert!(matches!(
        c.set("agents.nope=1"),
        Err(ConfigError::UnknownKey { .. })
    ));
    assert!(matches!(c.set("nope"), Err(ConfigError::SetSyntax { .. })));
    assert!(matches!(
        c.set("credit.mode=banana"),
        Err(ConfigError::BadValue { .. })
    ));
    assert!(matches!(
        c.set("agents.explorers=-3"),
        Err(ConfigError::BadValue { .. })
    ));
    c.set("heuristic.fov_voxels=7").unwrap();
    let err = c.validate().unwrap_err();
    assert!(err.to_string().contains("heuristic.fov_voxels"), "{err}");
    // The flat evaluation cells of all explorers: 2^27 at most.
    let mut c = Config::default();
    c.set("agents.explorers=65536").unwrap();
    c.set("agents.memory_targets=1").unwrap();
    c.set("agents.memory_evaluations=2048").unwrap();
    c.validate().unwrap();
    c.set("agents.memory_evaluations=2049").unwrap();
    let err = c.validate().unwrap_err();
    assert!(
        err.to_string().contains("agents.memory_evaluations"),
        "{err}"
    );
}

#[test]
fn unknown_keys_in_files_are_errors() {
    let err = Config::from_toml_str("[world]\nsize = 3\n").unwrap_err();
    assert!(err.contains("size"), "{err}");
}

/// `heuristic.fov_voxels = "neural_initial"` follows `evolution.initial_fov_voxels`, in a
/// file and through `--set`; it round-trips through TOML, and a word other than
/// `neural_initial` is refused naming the valid values.
#[test]
fn the_heuristic_fov_can_be_tied_to_the_neural_initial_fov() {
    let mut c = Config::default();
    assert_eq!(c.heuristic_fov_voxels(), 1);
    c.set("heuristic.fov_voxels=neural_initial").unwrap();
    assert_eq!(c.heuristic.fov_voxels, HeuristicFov::NeuralInitial);
    assert_eq!(c.heuristic_fov_voxels(), 9, "Table 1: the initial FOV 9");
    c.set("evolution.initial_fov_voxels=49").unwrap();
    assert_eq!(c.heuristic_fov_voxels(), 49);
    c.validate().unwrap();
    let text = c.to_toml();
    assert!(text.contains("fov_voxels = \"neural_initial\""), "{text}");
    assert_eq!(Config::from_toml_str(&text).unwrap(), c);
    c.set("heuristic.fov_voxels=25").unwrap();
    assert_eq!(c.heuristic_fov_voxels(), 25);
    let err = c.set("heuristic.fov_voxels=widest").unwrap_err();
    assert!(err.to_string().contains("neural_initial"), "{err}");
}

/// The readings added as settings parse by their names and keep today's behaviour as the
/// default.
#[test]
fn the_readings_are_settings_with_todays_defaults() {
    let mut c = Config::default();
    assert_eq!(c.evolution.motor_outputs, MotorOutputs::Raw);
    assert_eq!(c.evolution.cone_selection, ConeSelection::Slot);
    assert_eq!(
        c.evolution.mutation_distribution,
        MutationDistribution::Cauchy
    );
    c.set("evolution.motor_outputs=normalized").unwrap();
    c.set("evolution.cone_selection=subpopulation").unwrap();
    c.set("evolution.mutation_distribution=uniform").unwrap();
    assert_eq!(c.evolution.motor_outputs, MotorOutputs::Normalized);
    assert_eq!(c.evolution.cone_selection, ConeSelection::Subpopulation);
    assert_eq!(
        c.evolution.mutation_distribution,
        MutationDistribution::Uniform
    );
    assert!(c.set("evolution.motor_outputs=softmax").is_err());
}
