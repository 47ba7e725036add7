//! Tests of loading, overriding and validating configurations.

use super::*;

#[test]
fn uncalibrated_is_the_shipped_file_and_differs_in_the_four_calibrated_keys() {
    let file = include_str!("../../../configs/uncalibrated.toml");
    assert_eq!(Config::from_toml_str(file).unwrap(), Config::uncalibrated());
    let (old, new) = (Config::uncalibrated(), Config::calibrated_1());
    assert_ne!(old.world, new.world);
    assert_ne!(old.heuristic, new.heuristic);
    assert_eq!(
        (old.agents, old.evolution, old.detection, old.model),
        (new.agents, new.evolution, new.detection, new.model)
    );
}

/// `configs/calibrated-1.toml` names the first calibration's point, the defaults until issue
/// 40: read with today's defaults for the rest, it is the configuration `redrock-sim config`
/// printed then (committed as `schemas/tests/golden/defaults-calibrated-1.toml`, read as a
/// recorded config: the settings added since take the value before them), and each value it
/// names is one that calibration fitted, or one that changed since with the new defaults.
#[test]
fn calibrated_1_is_the_shipped_file_and_the_defaults_before_calibration_2() {
    let file = include_str!("../../../configs/calibrated-1.toml");
    let then = include_str!("../../tests/golden/defaults-calibrated-1.toml");
    let shipped = Config::from_toml_str(file).unwrap();
    assert_eq!(shipped, Config::from_recorded_toml(then).unwrap());
    assert_eq!(shipped, Config::calibrated_1());
    assert_ne!(shipped, Config::default());
    let named: toml::Table = toml::from_str(file).unwrap();
    let fitted_or_changed = [
        "world.valued_rocks",
        "world.structure_sigma_scale",
        "world.lander_voxels",
        "heuristic.fov_voxels",
        "model.discovery",
        "detection.false_positives",
        "detection.max_altitude_voxels",
        "evolution.burst",
    ];
    for (section, table) in &named {
        for key in table.as_table().unwrap().keys() {
            let k = format!("{section}.{key}");
            assert!(
                fitted_or_changed.contains(&k.as_str()),
                "{k} is neither calibrated nor changed with the defaults"
            );
        }
    }
}

/// `configs/calibrated.toml` names the point the defaults are: the second calibration's
/// (`configs/calibrated-2.toml`), with burst mutation at its default.
#[test]
fn calibrated_is_the_second_calibrations_point_and_the_defaults() {
    let file = include_str!("../../../configs/calibrated.toml");
    assert_eq!(include_str!("../../../configs/calibrated-2.toml"), file);
    let c = Config::from_toml_str(file).unwrap();
    assert_eq!(c, Config::default());
    assert_eq!(c.evolution.burst, Burst::Stagnation);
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
    assert_eq!(
        c.heuristic.fov_voxels,
        HeuristicFov::NeuralInitial,
        "calibrated (2)"
    );
    c.set("heuristic.fov_voxels=1").unwrap();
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

/// Burst mutation is on by default with ESP's values; `off`, `best_controller` and the two
/// parameters parse by their names; a window of 0 generations or a scale of 0 is refused
/// naming the field; a recorded config from before the setting ran without bursts.
#[test]
fn burst_settings_parse_validate_and_default_to_esp() {
    let mut c = Config::default();
    let e = &c.evolution;
    assert_eq!(
        (
            e.burst,
            e.burst_stagnation_generations,
            e.burst_cauchy_scale
        ),
        (Burst::Stagnation, 20, 0.3)
    );
    c.set("evolution.burst=off").unwrap();
    c.set("evolution.deploy_from=best_controller").unwrap();
    assert_eq!(c.evolution.burst, Burst::Off);
    assert_eq!(c.evolution.deploy_from, DeployFrom::BestController);
    assert!(c.to_toml().contains("deploy_from = \"best_controller\""));
    assert!(c.set("evolution.burst=sometimes").is_err());
    for (key, field) in [
        (
            "evolution.burst_stagnation_generations=0",
            "burst_stagnation_generations",
        ),
        ("evolution.burst_cauchy_scale=0", "burst_cauchy_scale"),
    ] {
        let mut c = Config::default();
        c.set(key).unwrap();
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains(field), "{err}");
    }
    let old: String = Config::default()
        .to_toml()
        .lines()
        .filter(|l| !l.starts_with("burst"))
        .collect::<Vec<_>>()
        .join("\n");
    let c = Config::from_recorded_toml(&old).unwrap();
    assert_eq!(c.evolution.burst, Burst::Off);
}

/// Splits one line of a CSV file written by polars (fields with commas are quoted, no
/// quotes inside quotes): enough for the calibration tables read below.
fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(String::new()),
            _ => fields.last_mut().unwrap().push(c),
        }
    }
    fields
}

/// The rows of a calibration table, each as (column, value) pairs.
fn csv_rows(text: &str) -> Vec<Vec<(String, String)>> {
    let mut lines = text.lines();
    let header = csv_fields(lines.next().unwrap());
    lines
        .map(|l| header.iter().cloned().zip(csv_fields(l)).collect())
        .collect()
}

fn field<'a>(row: &'a [(String, String)], name: &str) -> &'a str {
    &row.iter().find(|(k, _)| k == name).unwrap().1
}

/// `configs/calibrated-2.toml` names the second calibration's chosen point: the row of
/// step E's table marked chosen, with its reading from E's headroom table and the heuristic
/// FOV tied as docs/calibration-2.md fixes. It becomes the default only when the rule of
/// that page holds (headroom met on both seeds and a seed-2 objective within the fair band);
/// that rule kept the defaults (its seed-2 objective is 0.282), and issue 40 made the point
/// the default after it, for the reason docs/calibration-2.md gives below its dated line.
#[test]
fn calibrated_2_is_steps_e_chosen_point_and_the_default_only_by_the_rule() {
    let file = include_str!("../../../configs/calibrated-2.toml");
    let shipped = Config::from_toml_str(file).unwrap();
    shipped.validate().unwrap();
    // The script's own output, which the configs file copies below its header.
    let chosen = include_str!("../../../docs/calibration-2/chosen.toml");
    assert_eq!(Config::from_toml_str(chosen).unwrap(), shipped);

    let points = csv_rows(include_str!("../../../docs/calibration-2/E-points.csv"));
    let chosen_rows: Vec<_> = points
        .iter()
        .filter(|r| field(r, "chosen") == "true")
        .collect();
    assert_eq!(chosen_rows.len(), 1, "E-points.csv marks one point chosen");
    let row = chosen_rows[0];
    let mechanics = [
        "world.valued_rocks",
        "model.discovery",
        "detection.max_altitude_voxels",
        "world.structure_sigma_scale",
        "world.lander_voxels",
        "detection.false_positives",
    ];
    let mut expected = Config::default();
    for key in mechanics {
        expected.set(&format!("{key}={}", field(row, key))).unwrap();
    }
    expected.set("heuristic.fov_voxels=neural_initial").unwrap();
    let (outputs, limit) = field(row, "headroom_reading")
        .split_once(", ")
        .expect("a reading like motor_outputs=raw, initial_weight_limit=10");
    expected.set(&format!("evolution.{outputs}")).unwrap();
    expected.set(&format!("evolution.{limit}")).unwrap();
    assert_eq!(shipped, expected);

    // The same point and reading in D's headroom table (seed 1) and E's (seed 2).
    let same_point = |r: &[(String, String)]| {
        mechanics.iter().all(|k| field(r, k) == field(row, k))
            && format!(
                "motor_outputs={}, initial_weight_limit={}",
                field(r, "evolution.motor_outputs"),
                field(r, "evolution.initial_weight_limit")
            ) == field(row, "headroom_reading")
    };
    let headroom = |text: &str| -> bool {
        let rows = csv_rows(text);
        let found: Vec<_> = rows.iter().filter(|r| same_point(r)).collect();
        assert_eq!(found.len(), 1);
        field(found[0], "headroom") == "meets"
    };
    let seed_1 = headroom(include_str!(
        "../../../docs/calibration-2/D-headroom_points.csv"
    ));
    let seed_2 = headroom(include_str!(
        "../../../docs/calibration-2/E-headroom_points.csv"
    ));
    let objective: f64 = field(row, "objective").parse().unwrap();
    assert!(seed_1 && seed_2, "headroom met on both seeds");
    assert!(objective > 0.25, "the rule's fair band missed: {objective}");
    assert_eq!(Config::default(), shipped, "the default since issue 40");
}

/// The settings' table and the sections' fields name the same settings, in the same order:
/// a field added without its entry, or an entry without its field, fails here.
#[test]
fn every_field_has_one_entry_in_the_settings_table() {
    // The fields in the order `to_toml` writes them (a `toml::Table` would sort them).
    let mut section = String::new();
    let mut fields = Vec::new();
    for line in Config::default().to_toml().lines() {
        if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            name.clone_into(&mut section);
        } else if let Some((key, _)) = line.split_once(" = ") {
            fields.push(format!("{section}.{key}"));
        }
    }
    let entries: Vec<&str> = settings::keys().collect();
    assert_eq!(fields, entries);
}

/// Values just outside each setting's range, by its kind, taken from the table itself.
fn outside(valid: settings::Valid) -> Vec<String> {
    use settings::Valid;
    match valid {
        Valid::Int(lo, hi) => {
            let mut v = vec![(hi + 1).to_string()];
            if lo > 0 {
                v.push((lo - 1).to_string());
            }
            v
        }
        Valid::AtLeast(lo) => vec![(lo - 1).to_string()],
        Valid::Real(lo, hi) => vec![(lo - 0.5).to_string(), (hi + 0.5).to_string()],
        Valid::Positive => vec!["0".into(), "-1".into()],
        Valid::PositiveAtMost(hi) => vec!["0".into(), (hi * 2.0).to_string()],
        Valid::NonNegative => vec!["-1".into()],
        Valid::Bool => vec!["maybe".into()],
        Valid::Options(_) => vec!["no_such_reading".into()],
        Valid::Any | Valid::Rule(_) => Vec::new(),
    }
}

/// Every setting's range is enforced as its entry says: each value just outside it is
/// refused (by `--set` or by validation) naming the setting, and the values at its ends (and
/// each option of a reading) are accepted.
#[test]
fn every_range_in_the_table_is_enforced() {
    use settings::Valid;
    let mut checked = 0;
    for s in settings::all() {
        for bad in outside(s.valid) {
            let mut c = Config::default();
            let err = match c.set(&format!("{}={bad}", s.key)) {
                Err(e) => e,
                Ok(()) => c
                    .validate()
                    .expect_err(&format!("{}={bad} is outside {:?}", s.key, s.valid)),
            };
            let (_, field) = s.section_and_field();
            assert!(err.to_string().contains(field), "{}={bad}: {err}", s.key);
            checked += 1;
        }
        let inside: Vec<String> = match s.valid {
            Valid::Int(lo, hi) => vec![lo.to_string(), hi.to_string()],
            Valid::Real(lo, hi) => vec![lo.to_string(), hi.to_string()],
            Valid::PositiveAtMost(hi) => vec![hi.to_string()],
            Valid::Options(words) => words.iter().map(|w| (*w).to_owned()).collect(),
            _ => Vec::new(),
        };
        for good in inside {
            let mut c = Config::default();
            c.set(&format!("{}={good}", s.key))
                .unwrap_or_else(|e| panic!("{}={good} is inside {:?}: {e}", s.key, s.valid));
            // Its own range holds; a rule of another setting tied to it may not (8 voxels
            // leave no room for the default valued rocks).
            if let Err(e) = c.validate() {
                assert!(!e.to_string().contains(s.key), "{}={good}: {e}", s.key);
            }
        }
    }
    assert!(checked >= 50, "{checked} values outside the ranges");
}

/// Each setting added after runs were first recorded names a value before it that its field
/// reads, and a recording without the setting reads back with that value.
#[test]
fn a_recording_without_an_added_setting_reads_back_with_its_before_value() {
    let added: Vec<_> = settings::all().filter(|s| s.before.is_some()).collect();
    assert!(
        added.len() >= 9,
        "the nine settings added by the earlier issues"
    );
    for s in added {
        let (section, field) = s.section_and_field();
        let mut doc: toml::Table = toml::from_str(&Config::default().to_toml()).unwrap();
        doc[section].as_table_mut().unwrap().remove(field).unwrap();
        let c = Config::from_recorded_toml(&toml::to_string(&doc).unwrap()).unwrap();
        let back: toml::Table = toml::from_str(&c.to_toml()).unwrap();
        let want: toml::Table = toml::from_str(&format!("v = {}", s.before.unwrap())).unwrap();
        assert_eq!(back[section][field], want["v"], "{}", s.key);
    }
}

/// `docs/settings.md` holds the table `redrock-sim config --table` prints (regenerate it
/// with that command when a setting changes).
#[test]
fn the_docs_settings_table_is_the_tables_own() {
    let docs = include_str!("../../../docs/settings.md");
    let table = settings::markdown_table(&Config::default().to_toml());
    assert!(
        docs.contains(&table),
        "docs/settings.md is stale: regenerate its table with `redrock-sim config --table`"
    );
}

/// The ranges are the ones validation had before they were read from the table: each
/// message below is what the hand-written checks of `sim/src/config.rs` (at `7bd891f`) said
/// for the value, so a wrong range in an entry fails here, not only a check that ignores
/// its entry.
#[test]
fn the_table_keeps_the_ranges_validation_had() {
    for (set, said) in [
        (
            "world.size_voxels=7",
            "world.size_voxels = 7 is out of range: 8..=4096",
        ),
        (
            "world.centroids=65",
            "world.centroids = 65 is out of range: 1..=64",
        ),
        (
            "world.structure_sigma_scale=0.001",
            "world.structure_sigma_scale = 0.001 is out of range: 0.01..=100",
        ),
        (
            "world.max_agents_per_voxel=0",
            "world.max_agents_per_voxel = 0 is out of range: >= 1",
        ),
        (
            "agents.battery_units=0",
            "agents.battery_units = 0 is out of range: > 0",
        ),
        (
            "agents.lander_battery_units=-1",
            "agents.lander_battery_units = -1 is out of range: >= 0",
        ),
        (
            "agents.max_move_voxels=0.5",
            "agents.max_move_voxels = 0.5 is out of range: 1..=1000",
        ),
        (
            "agents.comm_range_voxels=0",
            "agents.comm_range_voxels = 0 is out of range: > 0",
        ),
        (
            "agents.heading_change_probability=1.5",
            "agents.heading_change_probability = 1.5 is out of range: 0..=1",
        ),
        (
            "simulation.iterations=0",
            "simulation.iterations = 0 is out of range: 1..=10000000",
        ),
        (
            "evolution.generations=0",
            "evolution.generations = 0 is out of range: 1..=100000",
        ),
        (
            "evolution.epochs=100001",
            "evolution.epochs = 100001 is out of range: 1..=100000",
        ),
        (
            "evolution.children_per_pair=1001",
            "evolution.children_per_pair = 1001 is out of range: 1..=1000",
        ),
        (
            "evolution.mutation_probability=2",
            "evolution.mutation_probability = 2 is out of range: 0..=1",
        ),
        (
            "evolution.cauchy_scale=0",
            "evolution.cauchy_scale = 0 is out of range: (0, 1e6]",
        ),
        (
            "evolution.weight_limit=2000000",
            "evolution.weight_limit = 2000000 is out of range: (0, 1e6]",
        ),
        (
            "evolution.checkpoint_every=0",
            "evolution.checkpoint_every = 0 is out of range: >= 1",
        ),
        (
            "evolution.burst_stagnation_generations=0",
            "evolution.burst_stagnation_generations = 0 is out of range: 1..=100000",
        ),
        (
            "evolution.burst_cauchy_scale=2000000",
            "evolution.burst_cauchy_scale = 2000000 is out of range: (0, 1e6]",
        ),
    ] {
        let mut c = Config::default();
        c.set(set).unwrap();
        let err = c.validate().unwrap_err().to_string();
        assert_eq!(err, format!("config field {said}"), "{set}");
    }
}
