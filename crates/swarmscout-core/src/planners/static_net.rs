//! The static random network baseline: drones placed uniformly at random in the area, never
//! moving (paper Section IV, "random static network").

use super::{Planner, View};
use crate::config::Config;
use crate::rng::Rng;
use crate::swarm::Swarm;

#[derive(Clone, Copy, Debug, Default)]
pub struct StaticNet;

impl Planner for StaticNet {
    fn is_static(&self) -> bool {
        true
    }

    fn init(&mut self, cfg: &Config, swarm: &mut Swarm, rng: &mut Rng) {
        for i in 0..swarm.len() {
            swarm.x[i] = rng.uniform() * cfg.world.area_side;
            swarm.y[i] = rng.uniform() * cfg.world.area_side;
            swarm.speed[i] = 0.0;
        }
    }

    fn decide(&mut self, _view: &View, _headings: &mut [f64], _rng: &mut Rng) {}
}
