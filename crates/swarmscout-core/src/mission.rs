//! The target, and the per-run record of detection and notification.

use crate::config::{Config, TargetStart};
use crate::rng::{key_hash, Key, Purpose, Rng};

/// One target: stationary, or moving on a straight line reflected at the area's border.
#[derive(Clone, Copy, Debug)]
pub struct Target {
    /// Position at the appearance time (m).
    pub x: f64,
    pub y: f64,
    /// Appearance time (s from mission start).
    pub start: f64,
    /// Velocity (m/s); zero for a stationary target.
    pub vx: f64,
    pub vy: f64,
}

/// `u` folded into `[0, side]` by reflections at 0 and `side`.
#[inline]
fn reflect_into(u: f64, side: f64) -> f64 {
    let m = u.rem_euclid(2.0 * side);
    if m > side {
        2.0 * side - m
    } else {
        m
    }
}

impl Target {
    /// The target of run `run`: uniform in the area, from its own stream (the same for every
    /// planner). `target_duration` is needed only when the start is uniform in `[0, T - t_d]`.
    pub fn draw(cfg: &Config, seed: u64, run: u64, target_duration: Option<f64>) -> Target {
        Self::draw_nth(cfg, seed, run, 0, target_duration)
    }

    /// Target `k` of run `run` (target 0 is [`draw`](Self::draw)'s); each from its own stream.
    pub fn draw_nth(cfg: &Config, seed: u64, run: u64, k: u32, target_duration: Option<f64>) -> Target {
        let mut rng = if k == 0 {
            Rng::stream(seed, run, Purpose::Target)
        } else {
            Rng::stream(key_hash(seed, run, Key::Target, k as u64, 0, 0), run, Purpose::Target)
        };
        let x = rng.uniform() * cfg.area_side;
        let y = rng.uniform() * cfg.area_side;
        let u = rng.uniform();
        let start = match cfg.target_start {
            TargetStart::Zero => 0.0,
            TargetStart::Fixed => cfg.target_start_time,
            TargetStart::Uniform => u * (cfg.mission_time - target_duration.unwrap_or(0.0)).max(0.0),
        };
        let (vx, vy) = if cfg.target_speed > 0.0 {
            let (sn, cs) = rng.angle().sin_cos();
            (cfg.target_speed * cs, cfg.target_speed * sn)
        } else {
            (0.0, 0.0)
        };
        Target { x, y, start, vx, vy }
    }

    /// Whether the target moves.
    #[inline]
    pub fn moves(&self) -> bool {
        self.vx != 0.0 || self.vy != 0.0
    }

    /// Position at mission time `t` (the start position before it appears).
    #[inline]
    pub fn at(&self, t: f64, side: f64) -> (f64, f64) {
        if !self.moves() {
            return (self.x, self.y);
        }
        let dt = (t - self.start).max(0.0);
        (
            reflect_into(self.x + self.vx * dt, side),
            reflect_into(self.y + self.vy * dt, side),
        )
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
