//! Keep inside: a drone whose next step would leave the area turns before it moves.

use crate::config::{BoundaryRule, Config};
use crate::geometry::inside_square;
use crate::math;
use crate::rng::Rng;
use crate::swarm::Swarm;

/// Tries of the boundary rule's draw before heading for the area's centre.
const MAX_BOUNDARY_DRAWS: usize = 64;

/// The boundary rule for drone `i` over a step of `dt`: returns whether it turned.
#[inline]
pub(crate) fn keep_inside(cfg: &Config, s: &mut Swarm, i: usize, dt: f64, rng: &mut Rng) -> bool {
    let step = s.speed[i] * dt;
    let side = cfg.world.area_side;
    if inside_square(s.x[i] + step * s.ux[i], s.y[i] + step * s.uy[i], side) {
        return false;
    }
    match cfg.motion.boundary_rule {
        BoundaryRule::Resample => {
            for _ in 0..MAX_BOUNDARY_DRAWS {
                let th = rng.angle();
                let (sn, cs) = math::sin_cos(th);
                if inside_square(s.x[i] + step * cs, s.y[i] + step * sn, side) {
                    s.set_heading(i, th);
                    return true;
                }
            }
        }
        BoundaryRule::Reflect => {
            let (mut ux, mut uy) = (s.ux[i], s.uy[i]);
            let nx = s.x[i] + step * ux;
            let ny = s.y[i] + step * uy;
            if !(0.0..=side).contains(&nx) {
                ux = -ux;
            }
            if !(0.0..=side).contains(&ny) {
                uy = -uy;
            }
            if inside_square(s.x[i] + step * ux, s.y[i] + step * uy, side) {
                s.set_heading(i, math::atan2(uy, ux));
                return true;
            }
        }
    }
    let c = side / 2.0;
    s.set_heading(i, math::atan2(c - s.y[i], c - s.x[i]));
    true
}
