//! Monte Carlo batches: many missions in parallel over rayon, each a [`Mission`] run to its end.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use rayon::prelude::*;

use crate::config::Config;
use crate::mission::{check_request_with, Mission, Options};
use crate::planners::{Planner, PlannerKind};
use crate::record::RunRecord;

/// A thread pool per thread count, built once.
pub(crate) fn pool(threads: usize) -> Arc<rayon::ThreadPool> {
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
/// run meets the same swarm, since such a planner does not react to detection). Returns
/// `false` (the run's records incomplete) if `stop` was set during it.
fn run_targets<P: Planner>(
    cfg: &Arc<Config>,
    planner: &mut P,
    seed: u64,
    run: u64,
    target_duration: Option<f64>,
    out: &mut Vec<RunRecord>,
    stop: &AtomicBool,
) -> bool {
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
        match m.run_until(stop) {
            Some(rec) => out.push(rec),
            None => return false,
        }
    }
    true
}

/// Room for the records of `runs` runs, or an error saying how much they would take (an
/// allocation the machine refuses is an error, never an abort).
fn reserve_records(cfg: &Config, runs: u64) -> Result<Vec<RunRecord>, String> {
    let n = runs.saturating_mul(u64::from(cfg.target.targets));
    let mut out = Vec::new();
    usize::try_from(n)
        .ok()
        .and_then(|n| out.try_reserve_exact(n).ok())
        .ok_or_else(|| {
            format!(
                "runs: `{runs}` runs x {} target(s) need {:.3e} bytes of records, more than this machine can allocate; ask for fewer runs at a time",
                cfg.target.targets,
                n as f64 * std::mem::size_of::<RunRecord>() as f64
            )
        })?;
    Ok(out)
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
    let never = AtomicBool::new(false);
    run_batch_until(cfg, seed, first_run, runs, threads, target_duration, &never)?
        .ok_or_else(|| "the batch was stopped".to_string())
}

/// [`run_batch`], stopped soon after `stop` is set (between runs, and inside a run every
/// [`crate::mission::STOP_CHECK_INCREMENTS`] increments): then `Ok(None)`. The records of an
/// unstopped batch are those of [`run_batch`], bit for bit.
pub fn run_batch_until(
    cfg: &Config,
    seed: u64,
    first_run: u64,
    runs: u64,
    threads: usize,
    target_duration: Option<f64>,
    stop: &AtomicBool,
) -> Result<Option<Vec<RunRecord>>, String> {
    // the request is checked once, by run_batch_with, with what this planner can do
    let kind = PlannerKind::from_name(&cfg.planner)?;
    run_batch_with(
        cfg,
        || kind.build(),
        seed,
        first_run,
        runs,
        threads,
        target_duration,
        stop,
    )
}

/// [`run_batch_until`] with any planner that can cross threads, one built by `make` per worker
/// thread (a planner compiled outside this crate, say, whose name the scenario's `planner`
/// field holds): the request is checked with what that planner can do. The records are those of
/// running each mission alone, in run order, for any thread count.
pub fn run_batch_with<P: Planner + Send, F: Fn() -> P + Sync + Send>(
    cfg: &Config,
    make: F,
    seed: u64,
    first_run: u64,
    runs: u64,
    threads: usize,
    target_duration: Option<f64>,
    stop: &AtomicBool,
) -> Result<Option<Vec<RunRecord>>, String> {
    let probe = make();
    check_request_with(
        cfg,
        probe.is_static(),
        probe.reacts_to_detection(),
        first_run,
        runs,
        target_duration,
    )?;
    let mut out = reserve_records(cfg, runs)?;
    let cfg = Arc::new(cfg.clone());
    let work = |out: &mut Vec<RunRecord>| {
        out.par_extend(
            (first_run..first_run + runs)
                .into_par_iter()
                .map_init(&make, |p, run| {
                    let mut recs = Vec::with_capacity(cfg.target.targets as usize);
                    if !stop.load(Ordering::Relaxed) {
                        run_targets(&cfg, p, seed, run, target_duration, &mut recs, stop);
                    }
                    recs
                })
                .flatten_iter(),
        )
    };
    if threads == 0 {
        work(&mut out)
    } else {
        pool(threads).install(|| work(&mut out))
    };
    Ok(if stop.load(Ordering::Relaxed) { None } else { Some(out) })
}

/// Why [`run_sequential_until`] stopped.
#[derive(Debug)]
pub enum Stopped<E> {
    /// The request was refused before any run (the message names the field).
    Invalid(String),
    /// `after_run` stopped it.
    By(E),
}

/// Runs `first_run .. first_run + runs` one after the other on this thread with `planner`
/// (planners that cannot cross threads, such as one written in Python), stopped soon after
/// `stop` is set (by the planner, say, when it fails mid-run). `before_run(planner, run)` is
/// called before each run; `after_run(planner)` after it (at once when `stop` was set), and
/// may stop the batch by returning an error (then it should return the reason).
#[allow(clippy::too_many_arguments)]
pub fn run_sequential_until<P: Planner, E>(
    cfg: &Config,
    planner: &mut P,
    seed: u64,
    first_run: u64,
    runs: u64,
    target_duration: Option<f64>,
    mut before_run: impl FnMut(&mut P, u64),
    mut after_run: impl FnMut(&mut P) -> Result<(), E>,
    stop: &AtomicBool,
) -> Result<Vec<RunRecord>, Stopped<E>> {
    // the planner given, not the scenario's named one, says what it can do
    check_request_with(
        cfg,
        planner.is_static(),
        planner.reacts_to_detection(),
        first_run,
        runs,
        target_duration,
    )
    .map_err(|e| Stopped::Invalid(e.into()))?;
    let mut recs = reserve_records(cfg, runs).map_err(Stopped::Invalid)?;
    let cfg = Arc::new(cfg.clone());
    for run in first_run..first_run + runs {
        before_run(planner, run);
        let whole = run_targets(&cfg, planner, seed, run, target_duration, &mut recs, stop);
        after_run(planner).map_err(Stopped::By)?;
        if !whole {
            return Err(Stopped::Invalid("the runs were stopped".into()));
        }
    }
    Ok(recs)
}
