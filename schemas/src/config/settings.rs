//! One entry per setting: its key, the one-line doc with the paper's section, its valid range
//! or options, and the value that recordings made before it existed imply.
//!
//! A setting is written once, in its section's file (`world.rs`, `agents.rs`,
//! `heuristic.rs`, `evolution.rs`, `model.rs`): its field with its type, its default, and its
//! entry here described ([`Setting`]: key, doc, [`Valid`], `before`) in the section's table.
//! [`super::validate`] checks the ranges from the entries,
//! [`super::text::fill_added_settings`] migrates old recordings from their `before` values,
//! `--set` lists their keys, and `redrock-sim config --table` prints them as the settings
//! table of `docs/settings.md` (a test keeps that file equal to the output). A test holds the
//! entries to the fields, key for key and in order: a field added without its entry (or an
//! entry without its field) fails it.

use std::fmt::Write as _;

/// What values a setting takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Valid {
    /// An integer in `lo..=hi`.
    Int(u64, u64),
    /// An integer of at least this.
    AtLeast(u64),
    /// A finite number in `lo..=hi`.
    Real(f64, f64),
    /// A finite number above 0.
    Positive,
    /// A finite number above 0 and at most this: `(0, hi]`.
    PositiveAtMost(f64),
    /// A finite number of at least 0.
    NonNegative,
    /// `true` or `false`.
    Bool,
    /// One of these words (a reading; serde refuses any other).
    Options(&'static [&'static str]),
    /// Anything of the field's type.
    Any,
    /// A rule of its own in [`super::validate`] (a list, or a tie to other settings), as
    /// these words say it.
    Rule(&'static str),
}

impl Valid {
    /// The valid values in words, as error messages and the settings table give them.
    #[must_use]
    pub fn describe(&self) -> String {
        match self {
            Self::Int(lo, hi) => format!("{lo}..={hi}"),
            Self::AtLeast(lo) => format!(">= {lo}"),
            Self::Real(lo, hi) => format!("{lo}..={hi}"),
            Self::Positive => "> 0".to_owned(),
            Self::PositiveAtMost(hi) => format!("(0, {hi:e}]"),
            Self::NonNegative => ">= 0".to_owned(),
            Self::Bool => "true or false".to_owned(),
            Self::Options(words) => words
                .iter()
                .map(|w| format!("`{w}`"))
                .collect::<Vec<_>>()
                .join(", "),
            Self::Any => "any".to_owned(),
            Self::Rule(words) => (*words).to_owned(),
        }
    }
}

/// One setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    /// `section.field`, as in TOML and `--set`.
    pub key: &'static str,
    /// What it is, in one line, with the paper's section or table where it has one.
    pub doc: &'static str,
    /// Its valid values.
    pub valid: Valid,
    /// For a setting added after runs were first recorded: the value (TOML text) that every
    /// build before it ran with, whatever today's default is. A recording that lacks the
    /// setting is read back with this value.
    pub before: Option<&'static str>,
}

impl Setting {
    /// The key's section and field.
    #[must_use]
    pub fn section_and_field(&self) -> (&'static str, &'static str) {
        self.key
            .split_once('.')
            .expect("every key is section.field")
    }
}

/// Every key, in the order of the sections and their fields.
pub fn keys() -> impl Iterator<Item = &'static str> {
    all().map(|s| s.key)
}

pub(super) const fn entry(key: &'static str, doc: &'static str, valid: Valid) -> Setting {
    Setting {
        key,
        doc,
        valid,
        before: None,
    }
}

pub(super) const fn added(
    key: &'static str,
    doc: &'static str,
    valid: Valid,
    before: &'static str,
) -> Setting {
    Setting {
        key,
        doc,
        valid,
        before: Some(before),
    }
}

impl Valid {
    /// A count of generations.
    pub const GENERATIONS: Self = Self::Int(1, 100_000);
    /// A probability.
    pub const PROBABILITY: Self = Self::Real(0.0, 1.0);
    /// A scale or limit of the genetic operators.
    pub const SCALE: Self = Self::PositiveAtMost(1e6);
    /// A caste's four action probabilities.
    pub const FOUR_PROBABILITIES: Self = Self::Rule("four probabilities in 0..=1 summing to 1");
}

/// Every setting, in the order of the sections and their fields: [`super::all_settings`].
pub fn all() -> impl Iterator<Item = &'static Setting> {
    super::all_settings()
}

/// The settings table of `docs/settings.md`: every setting with its default (from
/// `defaults_toml`, a configuration's TOML), its valid values and its doc, in Markdown.
///
/// # Panics
/// If `defaults_toml` is not TOML.
#[must_use]
pub fn markdown_table(defaults_toml: &str) -> String {
    let defaults: toml::Table = toml::from_str(defaults_toml).expect("the defaults parse");
    let mut out = String::from(
        "| setting | default | valid | what it is | before it existed |\n|---|---|---|---|---|\n",
    );
    for s in all() {
        let (section, field) = s.section_and_field();
        let default = defaults
            .get(section)
            .and_then(|t| t.get(field))
            .map_or_else(|| "(none)".to_owned(), ToString::to_string);
        let before = s.before.map_or_else(String::new, |b| format!("`{b}`"));
        let _ = writeln!(
            out,
            "| `{}` | `{}` | {} | {} | {} |",
            s.key,
            default,
            s.valid.describe().replace('|', "\\|"),
            s.doc,
            before
        );
    }
    out
}
