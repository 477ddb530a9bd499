//! The target, and the per-run record of detection and notification.

use crate::config::{Config, TargetStart};
use crate::rng::{Purpose, Rng};

/// One stationary target.
#[derive(Clone, Copy, Debug)]
pub struct Target {
    pub x: f64,
    pub y: f64,
    /// Appearance time (s from mission start).
    pub start: f64,
}

impl Target {
    /// The target of run `run`: uniform in the area, from its own stream (the same for every
    /// planner). `target_duration` is needed only when the start is uniform in `[0, T - t_d]`.
    pub fn draw(cfg: &Config, seed: u64, run: u64, target_duration: Option<f64>) -> Target {
        let mut rng = Rng::stream(seed, run, Purpose::Target);
        let x = rng.uniform() * cfg.area_side;
        let y = rng.uniform() * cfg.area_side;
        let u = rng.uniform();
        let start = match cfg.target_start {
            TargetStart::Zero => 0.0,
            TargetStart::Fixed => cfg.target_start_time,
            TargetStart::Uniform => u * (cfg.mission_time - target_duration.unwrap_or(0.0)).max(0.0),
        };
        Target { x, y, start }
    }
}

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
    }
}
