//! The per-run record of detection and notification, and its columns: defined here once, read
//! by the bindings and by the Python package.

use crate::target::Target;

/// What happened in one run. Times are measured from the target's appearance; NaN (or -1 for
/// the integer fields) where a thing never happened within the mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunRecord {
    pub run: u64,
    pub t_start: f64,
    pub target_x: f64,
    pub target_y: f64,
    pub t_detect: f64,
    pub detector: i64,
    pub immediate: bool,
    pub t_notify: f64,
    pub hops: i64,
    /// Which target of the run this record describes (0 unless `targets` > 1).
    pub target: u32,
    /// First false notification of the BS, from the target's appearance (s); NaN if none.
    pub t_false_notify: f64,
}

impl RunRecord {
    pub fn new(run: u64, target: &Target) -> Self {
        RunRecord {
            run,
            t_start: target.start,
            target_x: target.x,
            target_y: target.y,
            t_detect: f64::NAN,
            detector: -1,
            immediate: false,
            t_notify: f64::NAN,
            hops: -1,
            target: 0,
            t_false_notify: f64::NAN,
        }
    }

    /// Bitwise equality (NaN == NaN), for determinism checks.
    pub fn same_bits(&self, other: &Self) -> bool {
        self.run == other.run
            && self.t_start.to_bits() == other.t_start.to_bits()
            && self.target_x.to_bits() == other.target_x.to_bits()
            && self.target_y.to_bits() == other.target_y.to_bits()
            && self.t_detect.to_bits() == other.t_detect.to_bits()
            && self.detector == other.detector
            && self.immediate == other.immediate
            && self.t_notify.to_bits() == other.t_notify.to_bits()
            && self.hops == other.hops
            && self.target == other.target
            && self.t_false_notify.to_bits() == other.t_false_notify.to_bits()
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

/// Every column of a record, in order: the one definition of the record's schema.
pub const COLUMNS: [Column; 11] = [
    col("run", ColumnType::Int, "Monte Carlo run index"),
    col(
        "t_start",
        ColumnType::Float,
        "Target appearance time (s from mission start)",
    ),
    col("target_x", ColumnType::Float, "Target x at its appearance (m)"),
    col("target_y", ColumnType::Float, "Target y at its appearance (m)"),
    col(
        "t_detect",
        ColumnType::Float,
        "Detection time (s from t_start); NaN if never",
    ),
    col(
        "detector",
        ColumnType::OptionalInt,
        "The drone that detected first; missing if none",
    ),
    col(
        "immediate",
        ColumnType::Bool,
        "Whether the BS was notified at the detection instant",
    ),
    col(
        "t_notify",
        ColumnType::Float,
        "BS notification time (s from t_start); NaN if never",
    ),
    col(
        "hops",
        ColumnType::OptionalInt,
        "Hops of the notifying route; missing if none",
    ),
    col(
        "target",
        ColumnType::Int,
        "Which target of the run (0 unless targets > 1)",
    ),
    col(
        "t_false_notify",
        ColumnType::Float,
        "First false notification of the BS (s from t_start); NaN if none",
    ),
];

impl RunRecord {
    /// The record's values, in the order of [`COLUMNS`].
    pub fn values(&self) -> [Value; 11] {
        [
            Value::Int(self.run as i64),
            Value::Float(self.t_start),
            Value::Float(self.target_x),
            Value::Float(self.target_y),
            Value::Float(self.t_detect),
            Value::Int(self.detector),
            Value::Bool(self.immediate),
            Value::Float(self.t_notify),
            Value::Int(self.hops),
            Value::Int(self.target as i64),
            Value::Float(self.t_false_notify),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_follow_the_columns_types() {
        let t = Target {
            x: 1.0,
            y: 2.0,
            start: 3.0,
            vx: 0.0,
            vy: 0.0,
        };
        let r = RunRecord::new(7, &t);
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
    }
}
