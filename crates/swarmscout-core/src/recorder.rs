//! Recordings: one mission stepped increment by increment, every drone's state kept at
//! `t = 0` and at the end of every increment.

use std::sync::atomic::{AtomicBool, Ordering};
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
    /// Room for every frame of a whole mission of `cfg`.
    pub fn reserve(cfg: &Config) -> Result<Self, String> {
        let frames = cfg.n_steps().saturating_add(1);
        let cells = frames.saturating_mul(cfg.team.drones as u64);
        let mut f = Frames::default();
        let ok = (|| {
            let (frames, cells) = (usize::try_from(frames).ok()?, usize::try_from(cells).ok()?);
            f.times.try_reserve_exact(frames).ok()?;
            f.decided.try_reserve_exact(frames).ok()?;
            f.x.try_reserve_exact(cells).ok()?;
            f.y.try_reserve_exact(cells).ok()?;
            f.heading.try_reserve_exact(cells).ok()?;
            f.knows.try_reserve_exact(cells).ok()
        })();
        ok.ok_or_else(|| {
            format!(
                "the recording of {frames} frames x {} drones needs {:.3e} bytes, more than this machine can allocate; record a shorter mission (mission_time, time_step) or fewer drones",
                cfg.team.drones,
                cells as f64 * 25.0
            )
        })?;
        Ok(f)
    }

    /// The state of `m` now as the next frame (`decided`: the increment that ends now began
    /// with a decision).
    pub fn push<P: crate::planners::Planner>(&mut self, m: &Mission<P>, decided: bool) {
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
    let never = AtomicBool::new(false);
    record_run_until(cfg, seed, run, target_duration, until_end, &never)?
        .ok_or_else(|| "the recording was stopped".into())
}

/// [`record_run`], stopped (`Ok(None)`) soon after `stop` is set. The frames are reserved up
/// front: a recording the machine cannot hold is an error, not an abort.
pub fn record_run_until(
    cfg: &Config,
    seed: u64,
    run: u64,
    target_duration: Option<f64>,
    until_end: bool,
    stop: &AtomicBool,
) -> Result<Option<(RunRecord, Frames)>, String> {
    let opts = Options {
        every_increment: true,
        until_end,
    };
    let mut m = Mission::new(Arc::new(cfg.clone()), seed, run, 0, target_duration, opts)?;
    let mut frames = Frames::reserve(cfg)?;
    frames.push(&m, false);
    let mut k: u32 = 0;
    while m.step_increment() {
        frames.push(&m, m.decided_last());
        k = k.wrapping_add(1);
        if k.is_multiple_of(256) && stop.load(Ordering::Relaxed) {
            return Ok(None);
        }
    }
    Ok(Some((m.record(), frames)))
}
