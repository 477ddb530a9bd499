"""The writers of results folders and of the paper's figures follow the one output policy: a
`--out` folder that is a symbolic link (or not a folder) is refused, and so is a figure or table
path inside it that is a link, a FIFO or a folder, before anything is written there."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pytest

from swarmscout.cli import main
from swarmscout.errors import SwarmscoutError
from swarmscout.outputs import check_output_folder, make_output_folder

SWEEP = "[sweep]\nruns = 4\ntask_runs = 2\ntarget_durations = [300]\n[scenario]\ndrones = [4]\nmission_time = [200]\n"


def _cli(capsys, *args: str) -> tuple[int, str]:  # noqa: ANN001
    code = main(list(args))
    return code, capsys.readouterr().err


def _links(tmp_path: Path) -> dict[str, Path]:
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "to_dir").symlink_to(real)
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    (tmp_path / "file").write_text("x")
    os.mkfifo(tmp_path / "fifo")
    return {k: tmp_path / k for k in ("to_dir", "dangling", "file", "fifo")}


def test_sweep_out_folder_that_is_a_link_is_refused(capsys, tmp_path: Path) -> None:
    f = tmp_path / "sw.toml"
    f.write_text(SWEEP)
    for name, p in _links(tmp_path).items():
        code, err = _cli(capsys, "sweep", str(f), "--out", str(p))
        assert code == 2, (name, err)
        assert "--out" in err and "internal error" not in err, err
    assert list((tmp_path / "real").iterdir()) == []  # nothing written through the link
    assert not (tmp_path / "nowhere").exists()
    code, err = _cli(capsys, "sweep", str(f), "--out", str(tmp_path / "fresh"))
    assert code == 0, err


def test_ns3_out_folders_that_are_links_are_refused(tmp_path: Path) -> None:
    """The replay's and the study's folder checks (run before ns-3 is needed)."""
    from swarmscout.ns3.replay import output_folder

    for name, p in _links(tmp_path).items():
        with pytest.raises(SwarmscoutError, match="--out"):
            with output_folder(p):
                pass
        with pytest.raises(SwarmscoutError, match="--out"):
            check_output_folder(p)
    assert list((tmp_path / "real").iterdir()) == []
    with output_folder(tmp_path / "new") as table:
        assert table.name == "runs.parquet" and table.parent.is_dir()


def test_ns3_study_meta_is_checked(tmp_path: Path) -> None:
    from swarmscout.ns3.study import _claim_folder, load_study_sweep

    f = tmp_path / "sw.toml"
    f.write_text(SWEEP)
    study = load_study_sweep(f, runs=None, seed=None)
    out = tmp_path / "study"
    out.mkdir()
    (out / "study.json").symlink_to(tmp_path / "elsewhere.json")
    with pytest.raises(SwarmscoutError, match="study.json"):
        _claim_folder(out, study)
    assert not (tmp_path / "elsewhere.json").exists()
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "real_study", target_is_directory=True)
    with pytest.raises(SwarmscoutError, match="symbolic link"):
        _claim_folder(link, study)
    fresh = tmp_path / "fresh"
    _claim_folder(fresh, study)
    assert (fresh / "study.json").is_file()


def test_paper_figure_writer_refuses_links_and_fifos(tmp_path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from swarmscout.paper.figures import write_figure

    out = tmp_path / "figs"
    out.mkdir()
    data = pd.DataFrame({"x": [1, 2]})
    (out / "fig3.png").symlink_to(tmp_path / "target.png")
    os.mkfifo(out / "fig4.csv")
    (out / "fig5.pdf").mkdir()
    for name in ("fig3", "fig4", "fig5"):
        fig = plt.figure()
        with pytest.raises(SwarmscoutError, match="--out"):
            write_figure(fig, data, out, name)
        plt.close(fig)
    assert not (tmp_path / "target.png").exists()
    fig = plt.figure()
    paths = write_figure(fig, data, out, "fig6")
    assert [p.name for p in paths] == ["fig6.png", "fig6.pdf", "fig6.csv"] and all(p.is_file() for p in paths)
    (tmp_path / "linked").symlink_to(out)
    with pytest.raises(SwarmscoutError, match="symbolic link"):
        write_figure(plt.figure(), data, tmp_path / "linked", "fig7")
    plt.close("all")


def test_bench_plot_path_is_checked_before_measuring(capsys, tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "plot.png")
    code, err = _cli(capsys, "bench", "--plot", str(tmp_path / "plot.png"), "--drones", "6", "--runs", "10",
                     "--repeats", "1", "--reference-budget", "0", "--no-reproduce", "--python-drones", "0")
    assert code == 2 and "--plot" in err and "FIFO" in err, err


def test_make_output_folder(tmp_path: Path) -> None:
    p = make_output_folder(tmp_path / "a" / "b")
    assert p.is_dir()
    assert make_output_folder(p) == p  # an existing folder is fine
    f = tmp_path / "plain"
    f.write_text("")
    with pytest.raises(SwarmscoutError, match="not a folder"):
        make_output_folder(f)
