//! Monte Carlo batches: many missions in parallel over rayon, each a [`Mission`] run to its end.

use std::sync::Arc;

use rayon::prelude::*;

use crate::config::Config;
use crate::mission::{check_request, Mission, Options};
use crate::planners::{Planner, PlannerKind};
use crate::record::RunRecord;

/// A thread pool per thread count, built once.
fn pool(threads: usize) -> Arc<rayon::ThreadPool> {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let map = POOLS.get_or_init(|| Mutex::new(HashMap::new()));
    let mut map = map.lock().unwrap_or_else(|e| e.into_inner());
    map.entry(threads)
        .or_insert_with(|| {
            Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap_or_else(|_| {
                        rayon::ThreadPoolBuilder::new()
                            .num_threads(1)
                            .build()
                            .expect("a 1-thread pool")
                    }),
            )
        })
        .clone()
}

/// The records of run `run` with `planner`: one per target of the scenario (every target of a
/// run meets the same swarm, since such a planner does not react to detection).
fn run_targets<P: Planner>(
    cfg: &Arc<Config>,
    planner: &mut P,
    seed: u64,
    run: u64,
    target_duration: Option<f64>,
    out: &mut Vec<RunRecord>,
) {
    for k in 0..cfg.target.targets {
        let mut m = Mission::start(
            cfg.clone(),
            &mut *planner,
            seed,
            run,
            k,
            target_duration,
            Options::default(),
        );
        out.push(m.run());
    }
}

/// Runs `first_run .. first_run + runs` of `cfg` in parallel on `threads` threads (0: all
/// cores). The records are in run order and bit-identical for any thread count or split.
pub fn run_batch(
    cfg: &Config,
    seed: u64,
    first_run: u64,
    runs: u64,
    threads: usize,
    target_duration: Option<f64>,
) -> Result<Vec<RunRecord>, String> {
    check_request(cfg, first_run, runs, target_duration)?;
    let kind = PlannerKind::from_name(&cfg.planner)?;
    let cfg = Arc::new(cfg.clone());
    let work = || {
        (first_run..first_run + runs)
            .into_par_iter()
            .map_init(
                || kind.build(),
                |p, run| {
                    let mut recs = Vec::with_capacity(cfg.target.targets as usize);
                    run_targets(&cfg, p, seed, run, target_duration, &mut recs);
                    recs
                },
            )
            .flatten_iter()
            .collect::<Vec<_>>()
    };
    Ok(if threads == 0 {
        work()
    } else {
        pool(threads).install(work)
    })
}

/// Why [`run_sequential`] stopped.
#[derive(Debug)]
pub enum Stopped<E> {
    /// The request was refused before any run (the message names the field).
    Invalid(String),
    /// `after_run` stopped it.
    By(E),
}

/// Runs `first_run .. first_run + runs` one after the other on this thread with `planner`
/// (planners that cannot cross threads, such as one written in Python). `before_run(planner,
/// run)` is called before each run; `after_run(planner)` after it, and may stop the batch by
/// returning an error.
pub fn run_sequential<P: Planner, E>(
    cfg: &Config,
    planner: &mut P,
    seed: u64,
    first_run: u64,
    runs: u64,
    target_duration: Option<f64>,
    mut before_run: impl FnMut(&mut P, u64),
    mut after_run: impl FnMut(&mut P) -> Result<(), E>,
) -> Result<Vec<RunRecord>, Stopped<E>> {
    check_request(cfg, first_run, runs, target_duration).map_err(Stopped::Invalid)?;
    let cfg = Arc::new(cfg.clone());
    let mut recs = Vec::new();
    for run in first_run..first_run + runs {
        before_run(planner, run);
        run_targets(&cfg, planner, seed, run, target_duration, &mut recs);
        after_run(planner).map_err(Stopped::By)?;
    }
    Ok(recs)
}
