//! Recordings: one mission stepped increment by increment, every drone's state kept at
//! `t = 0` and at the end of every increment.

use std::sync::Arc;

use crate::config::Config;
use crate::mission::{Mission, Options};
use crate::record::RunRecord;

/// The frames of one run: per frame its time, and per frame and drone (row-major) the
/// position, heading and whether the drone knows of the target.
#[derive(Clone, Debug, Default)]
pub struct Frames {
    pub times: Vec<f64>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub heading: Vec<f64>,
    pub knows: Vec<bool>,
    /// Whether the increment that ends at this frame began with a decision.
    pub decided: Vec<bool>,
}

impl Frames {
    fn push<P: crate::planners::Planner>(&mut self, m: &Mission<P>, decided: bool) {
        let s = m.swarm();
        self.times.push(m.time());
        self.x.extend_from_slice(&s.x);
        self.y.extend_from_slice(&s.y);
        self.heading.extend_from_slice(&s.heading);
        self.knows.extend_from_slice(m.knows());
        self.decided.push(decided);
    }
}

/// Record run `run` of `cfg` (its first target). With `until_end` the recording goes on to
/// the mission's end after the BS is notified; the record is the same either way.
pub fn record_run(
    cfg: &Config,
    seed: u64,
    run: u64,
    target_duration: Option<f64>,
    until_end: bool,
) -> Result<(RunRecord, Frames), String> {
    let opts = Options {
        every_increment: true,
        until_end,
    };
    let mut m = Mission::new(Arc::new(cfg.clone()), seed, run, 0, target_duration, opts)?;
    let mut frames = Frames::default();
    frames.push(&m, false);
    while m.step_increment() {
        frames.push(&m, m.decided_last());
    }
    Ok((m.record(), frames))
}
