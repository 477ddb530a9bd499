//! What a scenario field is: its kind, unit, bounds, source and description, and the typed
//! error a check returns. The fields themselves are declared once, in [`crate::config`], with
//! the [`scenario_fields!`](crate::scenario_fields) macro of this module; everything else (the
//! configuration groups, their defaults, the per-field checks and the exported [`FIELDS`]
//! table that Python, the command line and the docs read) comes from that declaration.
//!
//! [`FIELDS`]: crate::config::FIELDS

use std::fmt;

use serde_json::Value as Json;

/// The longest rendering of a user's value in an error message (characters).
const SHOWN_CHARS: usize = 60;

/// What kind of value a field holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A finite real number.
    Number,
    /// A whole number.
    Integer,
    /// `true` or `false`.
    Bool,
    /// One of the listed names.
    Choice(&'static [&'static str]),
    /// A finite real number, or unset.
    OptionalNumber,
    /// One finite real number per drone, or unset.
    PerDrone,
    /// A name (the planner).
    Text,
}

impl Kind {
    /// The kind's name in the exported schema.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::Number => "number",
            Kind::Integer => "integer",
            Kind::Bool => "bool",
            Kind::Choice(_) => "choice",
            Kind::OptionalNumber => "optional_number",
            Kind::PerDrone => "per_drone",
            Kind::Text => "text",
        }
    }
}

/// Who decided a field's meaning and default.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// The paper states it (Section IV).
    Paper,
    /// The paper leaves it open; swarmscout chose the reading (docs/model.md).
    Chosen,
    /// A realism option beyond the paper; its default is the paper's model (docs/realism.md).
    Realism,
    /// A parameter of a planner beyond the paper's two (docs/planners.md).
    Planner,
}

impl Source {
    pub fn name(&self) -> &'static str {
        match self {
            Source::Paper => "paper",
            Source::Chosen => "chosen",
            Source::Realism => "realism",
            Source::Planner => "planner",
        }
    }
}

/// The values a number may take: an interval, each end open or closed; every number must also
/// be finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: f64,
    pub min_inclusive: bool,
    pub max: f64,
    pub max_inclusive: bool,
}

impl Bounds {
    /// Any finite number.
    pub const ANY: Bounds = Bounds {
        min: f64::NEG_INFINITY,
        min_inclusive: false,
        max: f64::INFINITY,
        max_inclusive: false,
    };
    /// No bounds (booleans and choices).
    pub const NONE: Bounds = Bounds::ANY;

    /// Greater than `min`.
    pub const fn gt(min: f64) -> Bounds {
        Bounds { min, ..Bounds::ANY }
    }

    /// At least `min`.
    pub const fn ge(min: f64) -> Bounds {
        Bounds {
            min,
            min_inclusive: true,
            ..Bounds::ANY
        }
    }

    /// In `[min, max]`.
    pub const fn closed(min: f64, max: f64) -> Bounds {
        Bounds {
            min,
            min_inclusive: true,
            max,
            max_inclusive: true,
        }
    }

    /// In `(min, max]`.
    pub const fn open_closed(min: f64, max: f64) -> Bounds {
        Bounds {
            min,
            min_inclusive: false,
            max,
            max_inclusive: true,
        }
    }

    /// Whether `v` is finite and within the bounds.
    pub fn allows(&self, v: f64) -> bool {
        let above = if self.min_inclusive {
            v >= self.min
        } else {
            v > self.min
        };
        let below = if self.max_inclusive {
            v <= self.max
        } else {
            v < self.max
        };
        v.is_finite() && above && below
    }

    /// The bounds in words: `"> 0"`, `"in [0, 1]"`, `"from 1 to 10000"` (integers), or `""`.
    pub fn describe(&self, integer: bool) -> String {
        let lo = self.min.is_finite();
        let hi = self.max.is_finite();
        match (lo, hi) {
            (false, false) => String::new(),
            (true, false) => format!("{} {}", if self.min_inclusive { ">=" } else { ">" }, self.min),
            (false, true) => format!("{} {}", if self.max_inclusive { "<=" } else { "<" }, self.max),
            (true, true) if integer && self.min_inclusive && self.max_inclusive => {
                format!("from {} to {}", self.min, self.max)
            }
            (true, true) => format!(
                "in {}{}, {}{}",
                if self.min_inclusive { '[' } else { '(' },
                self.min,
                self.max,
                if self.max_inclusive { ']' } else { ')' }
            ),
        }
    }
}

/// One scenario field as declared in [`crate::config`].
#[derive(Clone, Copy, Debug)]
pub struct FieldSpec {
    /// The name: a TOML key of a scenario file, the same in Python.
    pub name: &'static str,
    /// The configuration group holding it (`world`, `team`, ...).
    pub group: &'static str,
    pub kind: Kind,
    /// Its unit (`"m"`, `"s"`, `"m/s"`, `"1/s"`, `"dB"`, `"dBm"`, `"count"`, or `""`).
    pub unit: &'static str,
    pub bounds: Bounds,
    pub source: Source,
    /// What it means, in one sentence or two.
    pub doc: &'static str,
}

impl FieldSpec {
    /// What the field allows, in words: `"a finite number > 0"`, `"one of `a`, `b`"`.
    pub fn allowed(&self) -> String {
        let b = |what: &str, integer: bool| {
            let d = self.bounds.describe(integer);
            if d.is_empty() {
                what.to_string()
            } else {
                format!("{what} {d}")
            }
        };
        match self.kind {
            Kind::Number => b("a finite number", false),
            Kind::Integer => b("a whole number", true),
            Kind::Bool => "true or false".into(),
            Kind::Choice(names) => format!("one of {}", quoted(names)),
            Kind::OptionalNumber => format!("{}, or unset", b("a finite number", false)),
            Kind::PerDrone => format!("{}, one per drone, or unset", b("a list of finite numbers", false)),
            Kind::Text => "a name".into(),
        }
    }

    /// The error for a value outside the field's bounds.
    pub fn refuse(&self, value: impl fmt::Display) -> ConfigError {
        let allowed = self.allowed();
        ConfigError::new(&[self.name], value, format!("must be {allowed}"), allowed)
    }
}

/// `` `a`, `b`, `c` ``.
pub fn quoted(names: &[&str]) -> String {
    names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
}

/// A scenario (or run request) the engine refuses: the field or fields at fault, the value,
/// what is allowed, and what to do. Its `Display` is the one message every caller shows.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    /// The fields at fault, the first the one the user most likely set.
    pub fields: Vec<String>,
    /// The offending value as shown (shortened if long).
    pub value: String,
    /// What is allowed, in words.
    pub allowed: String,
    /// The whole message, beginning with the field's name.
    pub message: String,
    /// What to do about it, if there is more to say than `allowed`.
    pub hint: Option<String>,
}

impl ConfigError {
    /// `"{fields}: `{value}` {reason}"`.
    pub fn new(
        fields: &[&str],
        value: impl fmt::Display,
        reason: impl fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        let value = shorten(&value.to_string());
        ConfigError {
            fields: fields.iter().map(|f| f.to_string()).collect(),
            message: format!("{}: `{value}` {reason}", fields.join(" / ")),
            value,
            allowed: allowed.into(),
            hint: None,
        }
    }

    /// An error whose message is written out whole (cross-field checks).
    pub fn custom(
        fields: &[&str],
        value: impl fmt::Display,
        message: impl Into<String>,
        allowed: impl Into<String>,
    ) -> Self {
        ConfigError {
            fields: fields.iter().map(|f| f.to_string()).collect(),
            value: shorten(&value.to_string()),
            allowed: allowed.into(),
            message: message.into(),
            hint: None,
        }
    }

    pub fn with_hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ConfigError {}

impl From<ConfigError> for String {
    fn from(e: ConfigError) -> String {
        e.message
    }
}

/// `s`, cut to [`SHOWN_CHARS`] characters with an ellipsis.
pub fn shorten(s: &str) -> String {
    if s.chars().count() <= SHOWN_CHARS {
        return s.to_string();
    }
    let head: String = s.chars().take(SHOWN_CHARS).collect();
    format!("{head}...")
}

/// The declared kind of a field's Rust type.
pub trait FieldKind {
    const KIND: Kind;
}

/// A field's value, checked against its declaration and shown in the schema.
pub trait FieldValue {
    /// Check the value against `spec` (`drones`: the team's size, for per-drone lists).
    fn check(&self, spec: &FieldSpec, drones: usize) -> Result<(), ConfigError>;
    /// The value as JSON (the schema's default).
    fn json(&self) -> Json;
}

impl FieldKind for f64 {
    const KIND: Kind = Kind::Number;
}

impl FieldValue for f64 {
    fn check(&self, spec: &FieldSpec, _drones: usize) -> Result<(), ConfigError> {
        if spec.bounds.allows(*self) {
            Ok(())
        } else {
            Err(spec.refuse(self))
        }
    }

    fn json(&self) -> Json {
        Json::from(*self)
    }
}

macro_rules! integer_field {
    ($($t:ty),*) => {$(
        impl FieldKind for $t {
            const KIND: Kind = Kind::Integer;
        }

        impl FieldValue for $t {
            fn check(&self, spec: &FieldSpec, _drones: usize) -> Result<(), ConfigError> {
                if spec.bounds.allows(*self as f64) {
                    Ok(())
                } else {
                    Err(spec.refuse(self))
                }
            }

            fn json(&self) -> Json {
                Json::from(*self)
            }
        }
    )*};
}

integer_field!(usize, u32);

impl FieldKind for bool {
    const KIND: Kind = Kind::Bool;
}

impl FieldValue for bool {
    fn check(&self, _spec: &FieldSpec, _drones: usize) -> Result<(), ConfigError> {
        Ok(())
    }

    fn json(&self) -> Json {
        Json::from(*self)
    }
}

impl FieldKind for Option<f64> {
    const KIND: Kind = Kind::OptionalNumber;
}

impl FieldValue for Option<f64> {
    fn check(&self, spec: &FieldSpec, drones: usize) -> Result<(), ConfigError> {
        self.map_or(Ok(()), |v| v.check(spec, drones))
    }

    fn json(&self) -> Json {
        self.map_or(Json::Null, Json::from)
    }
}

impl FieldKind for Option<Vec<f64>> {
    const KIND: Kind = Kind::PerDrone;
}

impl FieldValue for Option<Vec<f64>> {
    fn check(&self, spec: &FieldSpec, drones: usize) -> Result<(), ConfigError> {
        let Some(values) = self else { return Ok(()) };
        if values.len() != drones {
            return Err(ConfigError::custom(
                &[spec.name, "drones"],
                format!("{} values", values.len()),
                format!(
                    "{}: {} values for {drones} drones; give one value per drone",
                    spec.name,
                    values.len()
                ),
                spec.allowed(),
            ));
        }
        match values.iter().find(|v| !spec.bounds.allows(**v)) {
            Some(v) => {
                let each = format!("a finite number {}", spec.bounds.describe(false));
                Err(ConfigError::new(
                    &[spec.name],
                    v,
                    format!("must be {each} (each of the per-drone values)"),
                    spec.allowed(),
                ))
            }
            None => Ok(()),
        }
    }

    fn json(&self) -> Json {
        self.as_ref().map_or(Json::Null, |v| Json::from(v.clone()))
    }
}

/// Declares a closed set of named options as an enum: each variant with its name in scenario
/// files and a description, the enum's `NAMES` (in order), [`FieldKind`] and [`FieldValue`].
#[macro_export]
macro_rules! options {
    ($(
        $(#[$meta:meta])*
        $name:ident { $( $(#[doc = $vdoc:literal])* $variant:ident = $text:literal ),+ $(,)? }
    )*) => {$(
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, serde::Deserialize, serde::Serialize, PartialEq, Eq)]
        pub enum $name {
            $( $(#[doc = $vdoc])* #[serde(rename = $text)] $variant, )+
        }

        impl $name {
            /// The options' names in scenario files, in order.
            pub const NAMES: &'static [&'static str] = &[$($text),+];

            /// The option's name in scenario files.
            pub fn name(&self) -> &'static str {
                match self { $( $name::$variant => $text, )+ }
            }
        }

        impl $crate::schema::FieldKind for $name {
            const KIND: $crate::schema::Kind = $crate::schema::Kind::Choice($name::NAMES);
        }

        impl $crate::schema::FieldValue for $name {
            fn check(&self, _spec: &$crate::schema::FieldSpec, _drones: usize) -> Result<(), $crate::schema::ConfigError> {
                Ok(())
            }

            fn json(&self) -> serde_json::Value {
                serde_json::Value::from(self.name())
            }
        }
    )*};
}

/// Declares every scenario field once, by group: its Rust type, default, unit, bounds, source
/// and description. From the declaration come each group's struct and `Default`, the
/// [`Config`](crate::config::Config) holding the groups, the table `FIELDS` (in declaration
/// order) and `Config::field_values`, which pairs each field's value with its declaration
/// (the per-field checks and the schema's defaults read it).
#[macro_export]
macro_rules! scenario_fields {
    ($(
        $(#[$gmeta:meta])*
        $group:ident: $Group:ident {
            $( $field:ident: $ty:ty = $default:expr, $unit:literal, $bounds:expr, $source:ident, $doc:literal; )+
        }
    )+) => {
        $(
            $(#[$gmeta])*
            #[derive(Clone, Debug, serde::Deserialize, serde::Serialize)]
            #[serde(deny_unknown_fields, default)]
            pub struct $Group {
                $( #[doc = $doc] pub $field: $ty, )+
            }

            impl Default for $Group {
                fn default() -> Self {
                    $Group { $( $field: $default, )+ }
                }
            }
        )+

        /// Every parameter of a mission as the engine uses it (ranges already on the ground),
        /// grouped by concern; the flat Python `Scenario` has the same field names. A field
        /// left out takes the group's `Default`: the paper's scenario.
        #[derive(Clone, Debug, serde::Deserialize, serde::Serialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct Config {
            /// The path planner every drone runs (a name of [`crate::planners::PlannerKind`]).
            pub planner: String,
            $( pub $group: $Group, )+
        }

        /// Every field of the scenario, in declaration order (the planner first).
        pub static FIELDS: &[$crate::schema::FieldSpec] = &[
            PLANNER_FIELD,
            $($(
                $crate::schema::FieldSpec {
                    name: stringify!($field),
                    group: stringify!($group),
                    kind: <$ty as $crate::schema::FieldKind>::KIND,
                    unit: $unit,
                    bounds: $bounds,
                    source: $crate::schema::Source::$source,
                    doc: $doc,
                },
            )+)+
        ];

        impl Config {
            /// Each field's value (the planner's excepted) with its declaration, in the order
            /// of [`FIELDS`].
            pub fn field_values(&self) -> Vec<(&'static $crate::schema::FieldSpec, &dyn $crate::schema::FieldValue)> {
                let values: Vec<&dyn $crate::schema::FieldValue> = vec![$($( &self.$group.$field, )+)+];
                FIELDS[1..].iter().zip(values).collect()
            }
        }
    };
}
