//! The target: where and when it appears, and how it moves.

use crate::config::{Config, TargetStart};
use crate::math;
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
        let x = rng.uniform() * cfg.world.area_side;
        let y = rng.uniform() * cfg.world.area_side;
        let u = rng.uniform();
        let start = match cfg.target.target_start {
            TargetStart::Zero => 0.0,
            TargetStart::Fixed => cfg.target.target_start_time,
            TargetStart::Uniform => u * (cfg.world.mission_time - target_duration.unwrap_or(0.0)).max(0.0),
        };
        let (vx, vy) = if cfg.target.target_speed > 0.0 {
            let (sn, cs) = math::sin_cos(rng.angle());
            (cfg.target.target_speed * cs, cfg.target.target_speed * sn)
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
