"""`swarmscout animate` and `swarmscout plot`: one mission animated, diagnostic plots."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..console import plain
from ..errors import SwarmscoutError
from ..outputs import check_output, check_outputs
from ..scenario import Scenario, load_scenario, make_scenario, parse_assignments

PLOT_KINDS = ("coverage", "routes", "cdf", "missed")


def _scenario(path: Optional[Path], sets: Optional[list[str]]) -> Scenario:
    overrides = parse_assignments(sets)
    if path is not None:
        return load_scenario(path, **overrides)
    return make_scenario({}, source="--set", **overrides)


def _record(scenario: Scenario, seed: int, run: int):
    try:
        from ..recording import record
    except ImportError as err:
        raise SwarmscoutError(f"cannot simulate: the engine is not available ({err})",
                              "build it (maturin develop), or pass --recording FILE.npz") from None
    return record(scenario, seed=seed, run=run)


def _load_recording(path: Path):
    from ..recording import Recording

    return Recording.load(path)


def _say(msg: str) -> None:
    print(plain(msg), file=sys.stderr)


def animate(
    scenario: Annotated[Optional[Path], typer.Argument(help="Scenario TOML file (default: the paper's).")] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="mission.gif, mission.mp4 or mission.html")] = Path("mission.gif"),
    set_: Annotated[Optional[list[str]], typer.Option("--set", help="Override a field: FIELD=VALUE (repeatable).")] = None,
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
    run: Annotated[Optional[int], typer.Option(
        help="Run index within the seed (default: the first run whose target is detected after it "
        "appears and then reported, so that the whole mission is on screen).")] = None,
    fps: Annotated[int, typer.Option(help="Frames per second of GIF/MP4.")] = 15,
    max_frames: Annotated[Optional[int], typer.Option(help="Most frames rendered (default 300; HTML 1000).")] = None,
    trail: Annotated[float, typer.Option(help="Trail length (s).")] = 60.0,
    dpi: Annotated[int, typer.Option(help="Resolution of GIF/MP4 frames.")] = 80,
    recording: Annotated[Optional[Path], typer.Option(help="Animate this recording (.npz) instead of simulating.")] = None,
    save_recording: Annotated[Optional[Path], typer.Option(help="Also save the recording to this .npz.")] = None,
) -> None:
    """Animate one mission to a GIF, an MP4 or a self-contained HTML viewer."""
    from ..viz.animate import FORMATS, check_animation_options
    from ..viz.animate import animate as animate_recording

    if output.suffix.lower() not in FORMATS:
        raise SwarmscoutError(f"cannot write `{output}`: unknown format `{output.suffix or '(none)'}`",
                              "use -o mission.gif, -o mission.mp4 or -o mission.html")
    check_animation_options(output, fps=fps, max_frames=max_frames, trail=trail, dpi=dpi)
    check_outputs(("-o/--output", output), ("--save-recording", save_recording))
    if recording is not None:
        if scenario is not None or set_:
            raise SwarmscoutError("--recording replays a saved run: it takes no scenario or --set",
                                  "drop the scenario, or drop --recording to simulate")
        rec = _load_recording(recording)
    else:
        sc = _scenario(scenario, set_)
        from .. import limits

        limits.recording(sc, 1, option="the animation")  # before choosing a run: the frames are the limit
        if run is None:
            from ..viz.pick import whole_mission_run

            run = whole_mission_run(sc, seed)
            _say(f"showing run {run} of seed {seed}: the first whose target is found after it appears and then "
                 "reported (--run R picks another)")
        rec = _record(sc, seed, run)
    if save_recording is not None:
        rec.save(save_recording)
        _say(f"recording saved to {save_recording}")
    animate_recording(rec, output, fps=fps, max_frames=max_frames, trail=trail, dpi=dpi)
    _say(f"wrote {output}")


def plot(
    kind: Annotated[str, typer.Argument(help="coverage | routes | cdf | missed")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Image file (.png, .pdf, .svg).")] = Path("plot.png"),
    records: Annotated[Optional[Path], typer.Option(help="Per-run records (.parquet) of a sweep (cdf, missed).")] = None,
    td: Annotated[Optional[float], typer.Option("--td", help="Target duration t_d (s); missed defaults to 2400.")] = None,
    recording: Annotated[Optional[list[str]], typer.Option(help="Recording .npz (coverage, routes; repeatable).")] = None,
    scenario: Annotated[Optional[Path], typer.Option(help="Scenario TOML to simulate (coverage, routes) or for the area (missed).")] = None,
    set_: Annotated[Optional[list[str]], typer.Option("--set", help="Override a field: FIELD=VALUE (repeatable).")] = None,
    runs: Annotated[int, typer.Option(help="Runs to simulate for coverage/routes without --recording.")] = 4,
    seed: Annotated[int, typer.Option(help="Random seed of simulated runs.")] = 0,
) -> None:
    """Diagnostic plots: covered area against Eq (1), routes to the BS, time CDFs, missed targets."""
    from ..viz import diagnostics as dg

    if kind not in PLOT_KINDS:
        raise SwarmscoutError(f"unknown plot `{kind}`", "KIND is one of " + ", ".join(PLOT_KINDS))
    if output.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise SwarmscoutError(f"cannot write `{output}`: unknown image format", "use .png, .pdf or .svg")
    check_output(output, "-o/--output")
    if not output.parent.is_dir():
        raise SwarmscoutError(f"cannot write `{output}`: folder `{output.parent}` does not exist", "create it first, or write elsewhere")
    if td is not None and not (math.isfinite(td) and td > 0):
        raise SwarmscoutError(f"--td: `{td}` is not allowed", "t_d must be a finite number of seconds > 0")
    if kind in ("coverage", "routes"):
        if recording:
            recs = [_load_recording(Path(p)) for p in recording]
        else:
            sc = _scenario(scenario, set_)
            if runs < 1:
                raise SwarmscoutError(f"--runs `{runs}` must be at least 1")
            from .. import limits

            limits.recording(sc, runs, option="--runs")
            recs = [_record(sc, seed, r) for r in range(runs)]
        (dg.coverage_plot if kind == "coverage" else dg.routes_plot)(recs, path=output)
    else:
        if records is None:
            raise SwarmscoutError(f"`plot {kind}` needs --records", "for example --records results/records.parquet")
        from ..io import read_records

        df = read_records(records)
        if kind == "cdf":
            dg.cdf_plot(df, td=td, path=output)
        else:
            side = _scenario(scenario, set_).area_side if (scenario or set_) else Scenario().area_side
            dg.missed_heatmap(df, td=2400.0 if td is None else td, area_side=side, path=output)
    _say(f"wrote {output}")
