//! The planner itself: pure Rust against swarmscout-core's `Planner` trait, no Python.
//!
//! `Wander`: fly straight; at each decision a due drone turns to a uniform heading with
//! probability `random_turn_probability` (a scenario field), drawing from the run's own stream
//! exactly as the built-in `random_direction` planner does, so the two give the same records
//! (the test of this template). Replace `decide` with your own rule.

use swarmscout_core::planners::{Planner, View};
use swarmscout_core::rng::Rng;

#[derive(Clone, Copy, Debug, Default)]
pub struct Wander;

impl Planner for Wander {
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
