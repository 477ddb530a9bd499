//! Random direction baseline (no interaction): a drone flies straight on, turned only by the
//! area's boundary rule. With `random_turn_probability = p > 0`, each decision also draws a
//! new uniform heading with probability `p` (one uniform draw per due drone and decision, and
//! one angle when it turns); with `p = 0` the planner draws nothing.

use super::{Planner, View};
use crate::rng::Rng;

#[derive(Clone, Copy, Debug, Default)]
pub struct RandomDirection;

impl Planner for RandomDirection {
    fn decide(&mut self, view: &View, headings: &mut [f64], rng: &mut Rng) {
        let p = view.cfg.planners.random_turn_probability;
        if p <= 0.0 {
            return;
        }
        for (i, h) in headings.iter_mut().enumerate() {
            if view.due[i] && rng.uniform() < p {
                *h = rng.angle();
            }
        }
    }
}
