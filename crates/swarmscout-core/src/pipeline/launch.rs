//! Launch: every drone above the BS (or spread over the area) with its speed and heading.

use crate::config::{Config, InitialHeading, Launch, SpeedModel};
use crate::rng::Rng;
use crate::swarm::Swarm;

/// The launch state. `vmax[i]` is drone `i`'s speed (fixed model) or the top of its uniform
/// speed draw.
pub(crate) fn launch(cfg: &Config, rng: &mut Rng, vmax: &[f64]) -> Swarm {
    let n = cfg.team.drones;
    let (bx, by) = cfg.bs();
    let mut s = Swarm::at(n, bx, by);
    for i in 0..n {
        s.speed[i] = match cfg.team.speed_model {
            SpeedModel::Fixed => vmax[i],
            SpeedModel::Uniform | SpeedModel::UniformPerDecision => rng.uniform() * vmax[i],
        };
    }
    match cfg.team.initial_heading {
        InitialHeading::Uniform => {
            for i in 0..n {
                let th = rng.angle();
                s.set_heading(i, th);
            }
        }
        InitialHeading::Spread => {
            let offset = rng.angle();
            for i in 0..n {
                s.set_heading(i, offset + std::f64::consts::TAU * i as f64 / n as f64);
            }
        }
    }
    if cfg.team.launch == Launch::Uniform {
        for i in 0..n {
            s.x[i] = rng.uniform() * cfg.world.area_side;
            s.y[i] = rng.uniform() * cfg.world.area_side;
        }
    }
    s
}
