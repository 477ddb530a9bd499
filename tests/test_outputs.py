"""Every output file under one policy: new paths and regular files are written, anything else
(a device node, a FIFO, a symbolic link, a folder, two outputs on one path) is refused with exit 2
naming the option and the path; user text (names, paths) printed without markup or control
characters."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from swarmscout.cli import main

SMALL = ["--set", "drones=2", "--set", "mission_time=200"]
RUN = ["run", "--runs", "3", "--td", "100", "-q", *SMALL]


def cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def hostile_targets(tmp_path: Path, name: str) -> dict[str, Path]:
    """A FIFO, a symbolic link (to a file that must stay untouched) and a folder, all named ``name``."""
    (tmp_path / "fifo").mkdir(parents=True)
    fifo = tmp_path / "fifo" / name
    os.mkfifo(fifo)
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    (tmp_path / "link").mkdir()
    link = tmp_path / "link" / name
    link.symlink_to(victim)
    folder = tmp_path / "folder" / name
    folder.mkdir(parents=True)
    return {"a FIFO": fifo, "a symbolic link": link, "a folder": folder}


def assert_untouched(tmp_path: Path, targets: dict[str, Path]) -> None:
    assert stat.S_ISFIFO(os.lstat(targets["a FIFO"]).st_mode)
    assert targets["a symbolic link"].is_symlink()
    assert (tmp_path / "victim.txt").read_text() == "keep me"
    assert targets["a folder"].is_dir()


@pytest.mark.parametrize("kind", ["a FIFO", "a symbolic link", "a folder"])
def test_run_out_refuses_what_is_not_a_regular_file(capsys, tmp_path, kind):
    targets = hostile_targets(tmp_path, "r.csv")
    code, _, err = cli(capsys, *RUN, "--out", targets[kind])
    assert code == 2, err
    assert "--out" in err and str(targets[kind]) in err and kind in err
    assert_untouched(tmp_path, targets)


def test_run_out_writes_a_new_path_and_replaces_a_regular_file(capsys, tmp_path):
    out = tmp_path / "r.csv"
    assert cli(capsys, *RUN, "--out", out)[0] == 0
    first = out.read_bytes()
    assert cli(capsys, *RUN, "--out", out)[0] == 0
    assert out.read_bytes() == first and stat.S_ISREG(os.lstat(out).st_mode)


def device_node(tmp_path: Path, name: str, minor: int) -> str:
    """A real character device: a fresh node of the kernel's null (minor 3) or full (minor 7)
    device in ``tmp_path`` where we may make one (root), else the system's own."""
    node = tmp_path / name
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, minor))
    except PermissionError:
        return f"/dev/{name}"
    return str(node)


@pytest.mark.parametrize(("name", "minor"), [("null", 3), ("full", 7)])
def test_export_events_to_a_device_node_is_refused_and_the_node_kept(capsys, tmp_path, name, minor):
    device = device_node(tmp_path, name, minor)
    code, _, err = cli(capsys, "export", *SMALL, "-o", tmp_path / "m.ns2", "--events", device)
    assert code == 2, err
    assert "--events" in err and device in err and "character device" in err
    after = os.lstat(device)
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == os.makedev(1, minor)
    assert not (tmp_path / "m.ns2").exists()  # refused before anything was written
    code, _, err = cli(capsys, *RUN, "--out", device)
    assert code == 2 and "--out" in err
    assert stat.S_ISCHR(os.lstat(device).st_mode)


@pytest.mark.parametrize("kind", ["a FIFO", "a symbolic link", "a folder"])
def test_export_out_refuses_what_is_not_a_regular_file(capsys, tmp_path, kind):
    targets = hostile_targets(tmp_path, "m.ns2")
    code, _, err = cli(capsys, "export", *SMALL, "-o", targets[kind], "--events", tmp_path / "e.json")
    assert code == 2, err
    assert "-o/--out" in err and kind in err
    assert_untouched(tmp_path, targets)


def test_export_with_one_path_for_both_outputs_is_refused(capsys, tmp_path):
    code, _, err = cli(capsys, "export", *SMALL, "-o", tmp_path / "m.ns2", "--events", tmp_path / "m.ns2")
    assert code == 2, err
    assert "-o/--out and --events" in err and "m.ns2" in err
    assert not (tmp_path / "m.ns2").exists()
    # the same file under two spellings is one path too
    os.chdir(tmp_path)
    code, _, err = cli(capsys, "export", *SMALL, "-o", "m.ns2", "--events", "./sub/../m.ns2")
    assert code == 2, err


@pytest.mark.parametrize("kind", ["a FIFO", "a symbolic link"])
def test_animate_output_and_saved_recording_refuse_what_is_not_a_regular_file(capsys, tmp_path, kind):
    html = hostile_targets(tmp_path / "h", "x.html")
    code, _, err = cli(capsys, "animate", *SMALL, "--run", "0", "-o", html[kind])
    assert code == 2, err
    assert "-o/--output" in err and kind in err
    assert_untouched(tmp_path / "h", html)
    npz = hostile_targets(tmp_path / "n", "x.npz")
    code, _, err = cli(capsys, "animate", *SMALL, "--run", "0", "-o", tmp_path / "ok.html", "--save-recording", npz[kind])
    assert code == 2, err
    assert "--save-recording" in err and kind in err
    assert_untouched(tmp_path / "n", npz)
    assert not (tmp_path / "ok.html").exists()


def test_plot_output_refuses_a_symbolic_link(capsys, tmp_path):
    targets = hostile_targets(tmp_path, "p.png")
    code, _, err = cli(capsys, "plot", "coverage", "--runs", "1", *SMALL, "-o", targets["a symbolic link"])
    assert code == 2, err
    assert "-o/--output" in err and "symbolic link" in err
    assert_untouched(tmp_path, targets)


SWEEP = ('[sweep]\nname = {name}\nruns = 2\nseed = 1\ntarget_durations = [100]\n\n[scenario]\n'
         'drones = 2\nmission_time = 200.0\nplanner = ["coverage", "connectivity"]\n')


def test_a_fifo_manifest_is_refused_not_read(capsys, tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(SWEEP.format(name='"fifo"'))
    out = tmp_path / "out"
    out.mkdir()
    os.mkfifo(out / "manifest.json")
    result: list[int] = []
    worker = threading.Thread(target=lambda: result.append(main(["sweep", str(sweep), "--out", str(out), "-q"])),
                              daemon=True)
    worker.start()
    worker.join(60)
    if worker.is_alive():  # unblock the reader so that the test process can end
        fd = os.open(out / "manifest.json", os.O_WRONLY | os.O_NONBLOCK)
        os.close(fd)
        pytest.fail("sweep blocked on a FIFO manifest.json")
    err = capsys.readouterr().err
    assert result == [2], err
    assert "manifest.json" in err and "FIFO" in err


def test_sweep_name_with_markup_and_terminal_escapes_is_printed_inert(capsys, tmp_path):
    sweep = tmp_path / "s.toml"
    # rich markup, an OSC 8 hyperlink and a colour sequence in the name
    sweep.write_text(SWEEP.format(name='"a[/nope][bold]\\u001b]8;;http://evil\\u001b\\\\x\\u001b]8;;\\u001b\\\\\\u001b[31m"'))
    code, out, err = cli(capsys, "sweep", sweep, "--out", tmp_path / "o")
    assert code == 0, err
    assert "\x1b" not in err and "\x1b" not in out
    assert "a[/nope][bold]\\x1b]8;;http://evil" in err  # shown, as text


def test_output_path_with_markup_is_written_and_reported_as_given(capsys, tmp_path):
    out = tmp_path / "runs[/v2]" / "[bold]records.csv"
    code, _, err = cli(capsys, *RUN, "--out", out)
    assert code == 0, err
    assert out.is_file() and f"records written to {out}" in err.replace("\n", "")
    mobility = out.parent / "[bold]m.ns2"  # in the folder `runs[/v2]` the run made
    code, _, err = cli(capsys, "export", *SMALL, "-o", mobility)
    assert code == 0, err
    assert mobility.is_file() and str(mobility) in err.replace("\n", "")


def test_error_quoting_a_path_with_control_characters_prints_them_as_escapes(capsys, tmp_path):
    bad = tmp_path / "x\x1b[31m.txt"
    code, _, err = cli(capsys, *RUN, "--out", bad)
    assert code == 2
    assert "\x1b" not in err and "x\\x1b[31m.txt" in err


def non_utf8_name(tmp_path: Path) -> Path:
    return tmp_path / os.fsdecode(b"r\xff\xfe.csv")  # surrogate escapes: not UTF-8


def test_a_non_utf8_output_name_is_written(capsys, tmp_path):
    out = non_utf8_name(tmp_path)
    code, _, err = cli(capsys, *RUN, "--out", out)
    assert code == 0, err
    assert os.path.exists(os.fsencode(out)) and "r\\udcff\\udcfe.csv" in err


@pytest.mark.parametrize("locale_env", [{"LC_ALL": "C", "PYTHONUTF8": "0", "PYTHONCOERCECLOCALE": "0"},
                                        {"LC_ALL": "C.UTF-8"}])
def test_non_utf8_and_non_ascii_output_names_under_the_c_locale(tmp_path, locale_env):
    env = {**os.environ, **locale_env}
    for name in (os.fsencode(non_utf8_name(tmp_path)), os.fsencode(tmp_path / "é ü.csv")):
        proc = subprocess.run([sys.executable, "-c", "import sys; from swarmscout.cli import main; sys.exit(main())",
                               *RUN, "--out", name], env=env, capture_output=True, timeout=120)
        assert proc.returncode == 0, proc.stderr.decode(errors="replace")
        assert os.path.exists(name) and b"records written to" in proc.stderr
        # and a refused one: exit 2, not 3
        proc = subprocess.run([sys.executable, "-c", "import sys; from swarmscout.cli import main; sys.exit(main())",
                               *RUN, "--out", name + b".nope"], env=env, capture_output=True, timeout=120)
        assert proc.returncode == 2, proc.stderr.decode(errors="replace")
