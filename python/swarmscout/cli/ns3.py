"""`swarmscout export` (a run's mobility and events for network simulators), `swarmscout ns3`
(runs replayed in ns-3) and `swarmscout study ns3` (the disc model against ns-3's routing)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

import typer

from ..console import err_console, safe
from ..errors import SwarmscoutError
from ..outputs import check_output, check_outputs
from ..scenario import check_runs, check_seed
from .run import build_scenario

SET_HELP = "Override a scenario field, FIELD=VALUE (repeatable); see `swarmscout fields`."


def export(
    scenario: Optional[Path] = typer.Argument(None, help="Scenario TOML file; without it, the paper's default scenario."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    seed: int = typer.Option(0, "--seed", help="Random seed."),
    run: int = typer.Option(0, "--run", help="Which run of the seed (0, 1, ...)."),
    fmt: str = typer.Option("ns2", "--format", help="ns2 (setdest trace), bonnmotion (movements) or csv."),
    out: Path = typer.Option(..., "-o", "--out", help="Mobility file to write."),
    events: Optional[Path] = typer.Option(
        None, "--events", help="Events file (JSON) to write; default: beside the mobility file, NAME.events.json "
        "for BonnMotion's NAME.movements.gz, else the file's name + .events.json."),
    recording: Optional[Path] = typer.Option(
        None, "--recording", help="Export this recording (.npz, from --save-recording) instead of running the scenario."),
    target_duration: Optional[float] = typer.Option(
        None, "--target-duration", help="t_d (s), needed with target_start = \"uniform\"."),
) -> None:
    """Write one run's mobility (exact waypoints: node i = drone i, the base station last) and its events."""
    from ..ns3.mobility import FORMATS, bonnmotion_name, events_path, write_events, write_mobility
    from ..recording import Recording, record

    if fmt not in FORMATS:
        raise SwarmscoutError(f"--format: `{fmt}` is not a mobility format", f"choose one of {', '.join(FORMATS)}")
    seed = check_seed(seed)
    ev = events or events_path(out, fmt)
    check_outputs(("-o/--out", out), ("--events", ev),
                  ("-o/--out (its BonnMotion .params)", Path(f"{bonnmotion_name(out)}.params") if fmt == "bonnmotion" else None))
    if isinstance(run, bool) or run < 0:
        raise SwarmscoutError(f"--run: `{run}` is not a run", "runs are numbered 0, 1, 2, ...")
    if recording is not None:
        if scenario is not None or set_:
            raise SwarmscoutError("--recording: a recording carries its scenario", "drop the SCENARIO argument and --set")
        rec = Recording.load(recording)
        if rec.run != run or rec.seed != seed:
            raise SwarmscoutError(
                f"--run {run} --seed {seed}: `{recording}` holds run {rec.run} of seed {rec.seed} only",
                f"pass --seed {rec.seed} --run {rec.run}, or export from the scenario")
    else:
        rec = record(build_scenario(scenario, set_), seed=seed, run=run, target_duration=target_duration)
    write_mobility(rec, out, fmt)
    write_events(rec, ev)
    params = f"\nparams: {bonnmotion_name(out)}.params" if fmt == "bonnmotion" else ""
    err_console().print(safe(f"mobility ({fmt}): {out}{params}\nevents: {ev}"))


def ns3(
    scenario: Optional[Path] = typer.Argument(None, help="Scenario TOML file; without it, the paper's default scenario."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    runs: int = typer.Option(20, "--runs", help="Runs to replay."),
    seed: int = typer.Option(0, "--seed", help="Random seed of the missions."),
    first_run: int = typer.Option(0, "--first-run", help="Index of the first run."),
    td: float = typer.Option(2400.0, "--td", help="Target duration t_d (s): delivered means by t_0 + t_d."),
    routing: str = typer.Option("olsr", "--routing", help="olsr, aodv or dsdv."),
    standard: str = typer.Option("80211a", "--wifi-standard", help="80211a, 80211b, 80211g or 80211n (lowest rate)."),
    channel: str = typer.Option("disc", "--channel", help="disc (exactly r_c and r_bs) or log-distance."),
    retry: str = typer.Option("interval", "--retry", help="interval (every --interval s), once, or backoff (doubling)."),
    interval: Optional[float] = typer.Option(None, "--interval", help="Retry interval (s); default: the decision period t_s."),
    senders: str = typer.Option("knowers", "--senders", help="knowers (every drone that senses the target) or detector."),
    warmup: float = typer.Option(60.0, "--warmup", help="Routing warm-up simulated before the detection (s)."),
    window: str = typer.Option("detection", "--window", help="Simulate from --warmup s before the detection, or before "
                               "the disc graph's first route from a knowing drone (route; disc channel only)."),
    rng_run: int = typer.Option(1, "--rng-run", help="ns-3 RngRun of the first run (run k: this + k)."),
    jobs: Optional[int] = typer.Option(None, "--jobs", help="Parallel ns-3 processes (default: all cores)."),
    out: Path = typer.Option(..., "--out", help="Folder for runs.parquet."),
    pcap: Optional[Path] = typer.Option(None, "--pcap", help="Folder for packet captures: node-I.pcap per node "
                                        "(run-K/node-I.pcap with several runs)."),
    ascii_: Optional[Path] = typer.Option(None, "--ascii", help="ns-3's ASCII trace of the Wi-Fi PHYs "
                                          "(FILE.run-K.tr with several runs)."),
    flowmon: Optional[Path] = typer.Option(None, "--flowmon", help="FlowMonitor's XML statistics (per run likewise)."),
    netanim: Optional[Path] = typer.Option(None, "--netanim", help="NetAnim's XML animation (per run likewise)."),
    keep: Optional[Path] = typer.Option(None, "--keep", help="Folder for each simulated run's trace, events and "
                                        "senders files (run-K.ns2, run-K.events.json, run-K.senders.txt)."),
    force: bool = typer.Option(False, "--force", help="Replace the runs.parquet an earlier run left in --out."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
    closed_loop: bool = typer.Option(False, "--closed-loop", help="Closed loop: step each mission with ns-3 "
                                     "(OLSR or AODV), the notification a UDP packet; with --set network=protocol the "
                                     "planners decide from ns-3's tables; takes --routing, --wifi-standard, --channel, "
                                     "--interval, --rng-run, --td, --jobs; on Dask, SLURM or Ray workers: `swarmscout sweep FILE --closed-loop`."),
) -> None:
    """Replay runs in ns-3 (802.11 ad hoc, OLSR/AODV/DSDV) and compare their delivery with the engine's notification."""
    from rich.progress import Progress

    if closed_loop:
        given = {"--retry": retry != "interval", "--senders": senders != "knowers", "--warmup": warmup != 60.0,
                 "--window": window != "detection", "--pcap": pcap is not None, "--ascii": ascii_ is not None,
                 "--flowmon": flowmon is not None, "--netanim": netanim is not None, "--keep": keep is not None}
        for flag, is_given in given.items():
            if is_given:
                raise SwarmscoutError(f"{flag}: not an option of --closed-loop",
                                      "a closed-loop run simulates the whole mission, every knowing drone sending "
                                      "every --interval s; drop " + flag)
        _closed_loop(scenario, set_, runs, seed, first_run, td, routing, standard, channel, interval, rng_run, jobs,
                     out, force, quiet)
        return
    from ..ns3.build import find_ns3
    from ..ns3.replay import ReplayOptions, ReplayOutputs, check_replay, output_folder, replay_runs, write_table
    from ..ns3.study import table_text
    from ..ns3.summary import summarize

    opts = ReplayOptions(routing=routing, standard=standard, channel=channel, retry=retry,  # type: ignore[arg-type]
                         interval=interval, senders=senders, warmup=warmup, rng_run=rng_run,
                         window=window).check()  # type: ignore[arg-type]
    if out.exists() and not out.is_dir():
        raise SwarmscoutError(f"--out: `{out}` is a file, not a folder", "give a folder path with --out")
    outputs = ReplayOutputs(pcap=pcap, ascii=ascii_, flowmon=flowmon, netanim=netanim, keep=keep).check("--")
    sc = build_scenario(scenario, set_)
    req, td, jobs = check_replay(sc, runs, seed, td, first_run=first_run, jobs=jobs, cli=True)
    runs, seed = req.runs, req.seed
    find_ns3()  # before the folder is made: a missing ns-3 leaves nothing behind
    with output_folder(out, force) as table:
        with Progress(console=err_console(), disable=quiet or not sys.stderr.isatty(), transient=True) as bar:
            task = bar.add_task(f"ns-3 {routing}", total=runs)
            df = replay_runs(sc, runs, seed, td, opts, first_run=first_run, jobs=jobs,
                             progress=lambda k: bar.advance(task, k), outputs=outputs)
        path = write_table(df, table, sc, seed, df.attrs["ns3_version"])
    sys.stdout.write(table_text(summarize(df)))
    err_console().print(safe(f"runs: {path}"))
    if any(v is not None for v in (pcap, ascii_, flowmon, netanim, keep)):
        done = int(df["simulated"].sum())
        err_console().print(f"outputs: written for the {done} simulated run(s) of {runs}" if done else
                            "outputs: none written, no run was simulated (no detection within --td)", highlight=False)


def _closed_loop(scenario: Optional[Path], set_: Optional[list[str]], runs: int, seed: int, first_run: int, td: float,
                 routing: str, standard: str, channel: str, interval: Optional[float], rng_run: int,
                 jobs: Optional[int], out: Path, force: bool, quiet: bool) -> None:
    """`swarmscout ns3 --closed-loop`: the runs in closed loop, their table and summary."""
    from rich.progress import Progress

    from ..ns3.build import find_ns3
    from ..ns3.closed_loop import ClosedLoopOptions, closed_loop, summary_text
    from ..ns3.replay import check_replay, output_folder, write_table

    opts = ClosedLoopOptions(routing=routing, standard=standard, channel=channel,  # type: ignore[arg-type]
                             interval=interval, rng_run=rng_run).check("--")
    if out.exists() and not out.is_dir():
        raise SwarmscoutError(f"--out: `{out}` is a file, not a folder", "give a folder path with --out")
    sc = build_scenario(scenario, set_)
    req, td, jobs = check_replay(sc, runs, seed, td, first_run=first_run, jobs=jobs, cli=True)
    find_ns3()  # before the folder is made: a missing ns-3 leaves nothing behind
    with output_folder(out, force) as table:
        with Progress(console=err_console(), disable=quiet or not sys.stderr.isatty(), transient=True) as bar:
            task = bar.add_task(f"ns-3 closed loop, {routing}", total=req.runs)
            df = closed_loop(sc, req.runs, req.seed, td, opts, first_run=req.first_run, jobs=jobs,
                             progress=lambda k: bar.advance(task, k))
        path = write_table(df, table, sc, req.seed, df.attrs["ns3_version"])
    sys.stdout.write(summary_text(df, td))
    err_console().print(safe(f"runs: {path}"))


def study(
    sweep_file: Optional[Path] = typer.Argument(
        None, help="Sweep TOML file ([sweep], [scenario] with lists, [[zip]], and an [ns3] table of replay options); "
        "default: the study of the ns-3 chapter (coverage vs connectivity, 6/15/26 drones, r_c 500/1000 m, "
        "t_d 2400 s, OLSR and AODV)."),
    runs: Optional[int] = typer.Option(None, "--runs", help="Runs per point in this chunk (overrides the file)."),
    first_run: int = typer.Option(0, "--first-run", help="First run of this chunk (add chunks to extend a study)."),
    seed: Optional[int] = typer.Option(None, "--seed", help="Seed shared by every point (overrides the file)."),
    jobs: Optional[int] = typer.Option(None, "--jobs", help="Parallel ns-3 processes (default: all cores)."),
    out: Path = typer.Option(Path("results/ns3-study"), "--out", help="Results folder (resumable)."),
) -> None:
    """The disc model against ns-3's routing over a sweep's points: p_notify and delays (full table in summary.csv)."""
    from ..ns3.replay import check_jobs
    from ..ns3.study import load_study_sweep, run_study, table_text, write_figures

    study = load_study_sweep(sweep_file, runs=None if runs is None else check_runs(runs, "--runs"),
                             seed=None if seed is None else check_seed(seed, "--seed"))
    jobs = None if jobs is None else check_jobs(jobs, "--jobs")
    summary = run_study(out, first_run=check_seed(first_run, "--first-run"), jobs=jobs, study=study,
                        say=lambda s: err_console().print(s, highlight=False, markup=False))
    summary.to_csv(check_output(out / "summary.csv", "--out"), index=False)
    figures = write_figures(summary, out / "figures")
    for p in figures:
        err_console().print(safe(f"figure: {p}"), highlight=False)
    if not figures:
        err_console().print("figures: drawn for grids over planner, drones and comm_range at one t_d only", highlight=False)
    sys.stdout.write(table_text(summary, study.sweep.varied))
    err_console().print(safe(f"full table: {out / 'summary.csv'}"), highlight=False)
