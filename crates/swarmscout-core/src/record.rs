//! The per-run record of detection and notification, and its columns: defined here once, read
//! by the bindings and by the Python package.

use crate::target::Target;

/// The record's struct, its constructor, [`RunRecord::same_bits`], [`COLUMNS`] and
/// [`RunRecord::values`], from one list of fields: `name: type = initial value, kind, doc;`
/// (the initial values may use the constructor's arguments, named in `fn new(run, target)`).
macro_rules! record {
    (
        $(#[$meta:meta])*
        pub struct $record:ident, fn new($run:ident: u64, $target:ident: &Target) {
            $($name:ident: $ty:ty = $init:expr, $kind:ident, $doc:literal;)*
        }
    ) => {
        $(#[$meta])*
        pub struct $record {
            $(#[doc = $doc] pub $name: $ty,)*
        }

        /// Every column of a record, in order: the one definition of the record's schema.
        pub const COLUMNS: [Column; $record::N] = [$(col(stringify!($name), ColumnType::$kind, $doc)),*];

        impl $record {
            /// How many fields (columns) a record has.
            pub const N: usize = [$(stringify!($name)),*].len();

            /// The record of run `run` against `target` before anything happened.
            pub fn new($run: u64, $target: &Target) -> Self {
                $record { $($name: $init,)* }
            }

            /// Bitwise equality (NaN == NaN), for determinism checks.
            pub fn same_bits(&self, other: &Self) -> bool {
                true $(&& Field::bits(self.$name) == Field::bits(other.$name))*
            }

            /// The record's values, in the order of [`COLUMNS`].
            pub fn values(&self) -> [Value; $record::N] {
                [$(Field::value(self.$name)),*]
            }
        }
    };
}

record! {
    /// What happened in one run. Times are measured from the target's appearance; NaN (or -1
    /// for the integer fields) where a thing never happened within the mission.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct RunRecord, fn new(run: u64, target: &Target) {
        run: u64 = run, Int, "Monte Carlo run index";
        t_start: f64 = target.start, Float, "Target appearance time (s from mission start)";
        target_x: f64 = target.x, Float, "Target x at its appearance (m)";
        target_y: f64 = target.y, Float, "Target y at its appearance (m)";
        t_detect: f64 = f64::NAN, Float, "Detection time (s from t_start); NaN if never";
        detector: i64 = -1, OptionalInt, "The drone that detected first; missing if none";
        immediate: bool = false, Bool, "Whether the BS was notified at the detection instant";
        t_notify: f64 = f64::NAN, Float, "BS notification time (s from t_start); NaN if never";
        hops: i64 = -1, OptionalInt, "Hops of the notifying route; missing if none";
        target: u32 = 0, Int, "Which target of the run (0 unless targets > 1)";
        t_false_notify: f64 = f64::NAN, Float, "First false notification of the BS (s from t_start); NaN if none";
    }
}

/// A type a record field can have: its bits (for [`RunRecord::same_bits`]) and its value.
trait Field: Copy {
    fn bits(self) -> u64;
    fn value(self) -> Value;
}

impl Field for u64 {
    fn bits(self) -> u64 {
        self
    }
    fn value(self) -> Value {
        Value::Int(self as i64)
    }
}

impl Field for u32 {
    fn bits(self) -> u64 {
        u64::from(self)
    }
    fn value(self) -> Value {
        Value::Int(i64::from(self))
    }
}

impl Field for i64 {
    fn bits(self) -> u64 {
        self as u64
    }
    fn value(self) -> Value {
        Value::Int(self)
    }
}

impl Field for f64 {
    fn bits(self) -> u64 {
        self.to_bits()
    }
    fn value(self) -> Value {
        Value::Float(self)
    }
}

impl Field for bool {
    fn bits(self) -> u64 {
        u64::from(self)
    }
    fn value(self) -> Value {
        Value::Bool(self)
    }
}

/// The type of a record column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnType {
    /// A whole number (run, target).
    Int,
    /// A whole number that may be missing, -1 where it is (detector, hops).
    OptionalInt,
    /// A float; NaN where a time never happened.
    Float,
    Bool,
}

/// One value of a record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Int(i64),
    Float(f64),
    Bool(bool),
}

/// A record column: its name, type and meaning.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    pub name: &'static str,
    pub kind: ColumnType,
    pub doc: &'static str,
}

const fn col(name: &'static str, kind: ColumnType, doc: &'static str) -> Column {
    Column { name, kind, doc }
}

/// The values of one column over many records, in the column's type.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    Int(Vec<i64>),
    Float(Vec<f64>),
    Bool(Vec<bool>),
}

/// The records by column, in the order of [`COLUMNS`]: what the bindings (this crate's, and
/// those of planner crates outside it) hand to Python, one array per column.
pub fn columns(recs: &[RunRecord]) -> Vec<(&'static Column, Values)> {
    let rows: Vec<_> = recs.iter().map(RunRecord::values).collect();
    COLUMNS
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let values = match c.kind {
                ColumnType::Int | ColumnType::OptionalInt => Values::Int(rows.iter().map(|r| r[k].as_i64()).collect()),
                ColumnType::Float => Values::Float(rows.iter().map(|r| r[k].as_f64()).collect()),
                ColumnType::Bool => Values::Bool(rows.iter().map(|r| r[k].as_bool()).collect()),
            };
            (c, values)
        })
        .collect()
}

impl Value {
    fn as_i64(self) -> i64 {
        match self {
            Value::Int(v) => v,
            other => unreachable!("an integer column holds {other:?}"),
        }
    }
    fn as_f64(self) -> f64 {
        match self {
            Value::Float(v) => v,
            other => unreachable!("a float column holds {other:?}"),
        }
    }
    fn as_bool(self) -> bool {
        match self {
            Value::Bool(v) => v,
            other => unreachable!("a bool column holds {other:?}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target() -> Target {
        Target {
            x: 1.0,
            y: 2.0,
            start: 3.0,
            vx: 0.0,
            vy: 0.0,
        }
    }

    #[test]
    fn values_follow_the_columns_types() {
        let r = RunRecord::new(7, &target());
        for (c, v) in COLUMNS.iter().zip(r.values()) {
            let ok = matches!(
                (c.kind, v),
                (ColumnType::Int | ColumnType::OptionalInt, Value::Int(_))
                    | (ColumnType::Float, Value::Float(_))
                    | (ColumnType::Bool, Value::Bool(_))
            );
            assert!(ok, "{}: {v:?}", c.name);
        }
        assert_eq!(r.values()[0], Value::Int(7));
        assert_eq!(COLUMNS.len(), RunRecord::N);
    }

    #[test]
    fn same_bits_reads_every_field() {
        let r = RunRecord::new(7, &target());
        assert!(r.same_bits(&r.clone()), "NaN equals NaN");
        let changed = [
            RunRecord {
                t_false_notify: 1.0,
                ..r
            },
            RunRecord { target: 1, ..r },
            RunRecord { immediate: true, ..r },
            RunRecord { run: 8, ..r },
            RunRecord { hops: 2, ..r },
        ];
        for c in changed {
            assert!(!r.same_bits(&c), "{c:?}");
        }
    }
}
