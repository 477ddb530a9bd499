"""Hostile recordings: `.npz` files made from a valid one, through the commands that read them.

Each file goes through `swarmscout animate --recording X -o page.html` and `swarmscout export
--recording X` in-process; every call ends in exit 0 (a valid recording, drawn and exported
with finite numbers) or exit 2 with a message naming the file, within a time limit; never an
internal error (3), a traceback or a hang. The named cases below are the ones found by hand; the
hypothesis test generates more of the same kinds (wrong dtypes, shapes, NaN and infinities, huge
integers, missing and extra entries, hostile strings).
"""

from __future__ import annotations

import io
import json
import math
import re
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from swarmscout.cli import main
from swarmscout.recording import _ARRAYS, _SCALARS, FORMAT_VERSION, Recording, RecordingError, _jsonable, synthetic_recording

BASE = synthetic_recording(n_drones=4, seconds=20, seed=3)
#: The longest a call may take on a recording this small (s).
LIMIT = 20.0
SCRIPT = "</title><script>window.__pwned = 1</script><title>"


def _members(rec: Recording = BASE) -> dict[str, object]:
    """The entries of ``rec``'s file as ``Recording.save`` writes them, the JSON ones as Python values."""
    meta = {k: _jsonable(getattr(rec, k)) for k in _SCALARS}
    meta["format_version"] = FORMAT_VERSION
    out: dict[str, object] = {k: np.array(getattr(rec, k)) for k in _ARRAYS}
    out["scenario"] = json.loads(json.dumps(rec.scenario))
    out["meta"] = meta
    return out


def _write(path: Path, members: dict[str, object]) -> Path:
    """An .npz of ``members``: arrays as they are, ``scenario``/``meta`` as JSON text (or a raw
    ``scenario_json``/``meta_json`` entry, if given)."""
    entries = {k: v for k, v in members.items() if k not in ("scenario", "meta")}
    for key in ("scenario", "meta"):
        if key in members and f"{key}_json" not in entries:
            entries[f"{key}_json"] = np.array(json.dumps(members[key]))
    np.savez_compressed(path, **entries)
    return path


def _calls(tmp: Path, path: Path, rec_seed: object = 3, rec_run: object = 0) -> list[list[str]]:
    return [
        ["animate", "--recording", str(path), "-o", str(tmp / "page.html")],
        ["export", "--recording", str(path), "-o", str(tmp / "m.ns2"), "--seed", str(rec_seed), "--run", str(rec_run)],
    ]


def _check(capsys, tmp: Path, path: Path) -> list[int]:
    """Run both commands on ``path``; each ends in 0 (with finite output) or a named 2, in time."""
    codes = []
    for args in _calls(tmp, path):
        for out in ("page.html", "m.ns2", "m.ns2.events.json"):
            (tmp / out).unlink(missing_ok=True)
        t0 = time.perf_counter()
        code = main(args)
        took = time.perf_counter() - t0
        _, err = capsys.readouterr()
        assert code in (0, 2), (args, code, err)
        assert "Traceback" not in err and "internal error" not in err, err
        assert took < LIMIT, (args, took)
        if code == 2:
            assert path.name in err, err  # the file is named
            assert len(err) < 2000, len(err)  # and what it holds is not echoed in full
        elif args[0] == "export":
            trace = (tmp / "m.ns2").read_text()
            assert not re.search(r"\b(nan|inf)\b", trace, re.IGNORECASE), trace[:300]
        else:
            page = (tmp / "page.html").read_text()
            assert "<script>window.__pwned" not in page
        codes.append(code)
    return codes


def test_the_base_recording_is_drawn_and_exported(capsys, tmp_path: Path) -> None:
    path = _write(tmp_path / "ok.npz", _members())
    assert _check(capsys, tmp_path, path) == [0, 0]
    back = Recording.load(path)
    assert np.array_equal(back.positions, BASE.positions) and back.seed == BASE.seed


def _set(key: str, value: object):
    def change(m: dict) -> None:
        m[key] = value
    return change


def _meta(key: str, value: object):
    def change(m: dict) -> None:
        m["meta"][key] = value
    return change


def _scenario(key: str, value: object):
    def change(m: dict) -> None:
        m["scenario"][key] = value
    return change


def _element(key: str, index: tuple, value: object):
    def change(m: dict) -> None:
        a = np.array(m[key])
        a[index] = value
        m[key] = a
    return change


def _drop(key: str):
    def change(m: dict) -> None:
        m.pop(key)
    return change


def _zero_frames(m: dict) -> None:
    for k in ("times", "positions", "headings", "knowers"):
        m[k] = np.array(m[k])[:0]


def _positions_frames(m: dict) -> None:
    m["times"] = np.array(m["times"])[:0]


#: (name, change, words the message has): each makes the file hostile in one way.
CASES = [
    ("extra meta key", _meta("colour", "red"), ["colour"]),
    ("meta is a list", _set("meta", [1, 2, 3]), ["meta_json"]),
    ("meta without run", lambda m: m["meta"].pop("run"), ["meta_json", "run"]),
    ("meta is deeply nested", _set("meta_json", np.array("[" * 100_000 + "]" * 100_000)), ["not a swarmscout recording"]),
    ("seed is a script", _meta("seed", SCRIPT), ["seed"]),
    ("seed is a float", _meta("seed", 1.5), ["seed"]),
    ("seed is huge", _meta("seed", 2**80), ["seed"]),
    ("run is a list", _meta("run", [0]), ["run"]),
    ("t_detect is a string", _meta("t_detect", "5"), ["t_detect"]),
    ("immediate is a number", _meta("immediate", 1), ["immediate"]),
    ("detector beyond the drones", _meta("detector", 4), ["detector"]),
    ("target_start infinite", _meta("target_start", "inf"), ["target_start"]),
    ("format version 2", _meta("format_version", 2), ["format_version"]),
    ("zero frames", _zero_frames, ["frame"]),
    ("times shorter than positions", _positions_frames, ["times"]),
    ("route beyond the drones", _set("route", np.array([0, 9], np.int32)), ["route", "9"]),
    ("route of 2^31-1", _set("route", np.array([2**31 - 1], np.int64)), ["route"]),
    ("links beyond the drones", _element("links", (0, 1), 40), ["links", "40"]),
    ("hop count 2^31-1", _element("hops", (0, 0), 2**31 - 1), ["hops", "2147483647"]),
    ("hop count above int32", _set("hops", np.full((len(BASE.hops), 4), 2**40, np.int64)), ["hops"]),
    ("hop count 0", _element("hops", (0, 0), 0), ["hops"]),
    ("decision frame beyond the frames", _element("decision_frames", (-1,), 10**6), ["decision_frames"]),
    ("link offsets decrease", _element("link_offsets", (1,), -3), ["link_offsets"]),
    ("infinite position", _element("positions", (3, 1, 0), np.inf), ["positions", "inf"]),
    ("NaN position", _element("positions", (3, 1, 1), np.nan), ["positions", "nan"]),
    ("position far outside", _element("positions", (3, 1, 1), 1e300), ["positions"]),
    ("NaN time", _element("times", (2,), np.nan), ["times"]),
    ("times decrease", _element("times", (2,), -1.0), ["times"]),
    ("a frame time repeated", _element("times", (2,), float(BASE.times[1])), ["times"]),
    ("NaN target", _element("target", (0,), np.nan), ["target"]),
    ("NaN heading", _element("headings", (1, 1), np.nan), ["headings"]),
    ("positions as text", _set("positions", np.full((41, 4, 2), "x")), ["positions", "dtype"]),
    ("positions complex", _set("positions", np.zeros((41, 4, 2), complex)), ["positions", "dtype"]),
    ("knowers as numbers", _set("knowers", np.zeros((41, 4), np.int8)), ["knowers"]),
    ("links of odd length", _set("links", np.zeros(3, np.int32)), ["links"]),
    ("target of 3 numbers", _set("target", np.zeros(3)), ["target"]),
    ("missing entry", _drop("hops"), ["hops"]),
    ("extra entry", _set("extra", np.zeros(2)), ["extra"]),
    ("scenario unknown field", _scenario("colour", "red"), ["colour"]),
    ("scenario is a list", _set("scenario", [1]), ["scenario"]),
    ("scenario string for a number", _scenario("comm_range", "far"), ["comm_range"]),
    ("scenario other drone count", _scenario("drones", 9), ["drones"]),
    ("scenario planner is a script", _scenario("planner", "<!--<script>"), ["planner"]),
]


@pytest.mark.parametrize("name, change, words", CASES, ids=[c[0] for c in CASES])
def test_a_hostile_recording_is_refused_naming_it(capsys, tmp_path: Path, name, change, words) -> None:
    members = _members()
    change(members)
    path = _write(tmp_path / "hostile.npz", members)
    with pytest.raises(RecordingError) as err:
        Recording.load(path)
    text = str(err.value)
    assert "hostile.npz" in text, text
    for word in words:
        assert word.lower() in text.lower(), (word, text)
    assert len(text) < 2000, len(text)
    assert _check(capsys, tmp_path, path) == [2, 2]
    assert not (tmp_path / "m.ns2").exists() and not (tmp_path / "page.html").exists()


def _zip_bomb(path: Path) -> Path:
    """A valid recording whose ``positions`` entry declares 10^12 frames (and holds a few bytes)."""
    _write(path, _members())
    with zipfile.ZipFile(path) as z:
        entries = {n: z.read(n) for n in z.namelist()}
    header = {"descr": "<f8", "fortran_order": False, "shape": (10**12, 4, 2)}
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, header)
    entries["positions.npy"] = buf.getvalue() + b"\0" * 64
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for n, data in entries.items():
            z.writestr(n, data)
    return path


def test_an_array_declared_larger_than_memory_is_refused_before_reading(capsys, tmp_path: Path) -> None:
    path = _zip_bomb(tmp_path / "bomb.npz")
    assert path.stat().st_size < 100_000
    t0 = time.perf_counter()
    with pytest.raises(Exception) as err:
        Recording.load(path)
    assert time.perf_counter() - t0 < 5
    assert "bomb.npz" in str(err.value) and "memory" in str(err.value), str(err.value)
    assert _check(capsys, tmp_path, path) == [2, 2]


@pytest.mark.parametrize("content", [b"", b"not a zip", b"PK\x03\x04broken"], ids=["empty", "text", "broken zip"])
def test_a_file_that_is_no_npz_is_refused(capsys, tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "junk.npz"
    path.write_bytes(content)
    assert _check(capsys, tmp_path, path) == [2, 2]


def test_a_single_array_file_is_refused(capsys, tmp_path: Path) -> None:
    path = tmp_path / "single.npz"
    with open(path, "wb") as f:
        np.save(f, np.zeros(3))
    assert _check(capsys, tmp_path, path) == [2, 2]


# --- generated -------------------------------------------------------------------------------

HOSTILE_NUMBERS = [np.nan, np.inf, -np.inf, -1, 0, 2**31 - 1, 2**31, -(2**31) - 1, 2**63 - 1, 1e300, -1e300]
hostile_json = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70), st.floats(allow_nan=True), st.text(max_size=30),
              st.sampled_from([SCRIPT, "<!--<script>", "inf", "nan", "\u2028", "&amp;", "]]>"])),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3),
    max_leaves=6,
)
dtypes = st.sampled_from(["f8", "f4", "f2", "i8", "i4", "i1", "u8", "u1", "?", "c16", "U3", "S3"])


@st.composite
def array_change(draw):
    key = draw(st.sampled_from(list(_ARRAYS)))
    how = draw(st.sampled_from(["element", "dtype", "shape", "drop", "empty"]))
    value = draw(st.sampled_from(HOSTILE_NUMBERS))
    dtype = draw(dtypes)
    shape = tuple(draw(st.lists(st.integers(0, 5), max_size=3)))
    where = draw(st.integers(0, 10**6))

    def change(m: dict) -> None:
        if key not in m:  # dropped by an earlier change
            return
        a = np.array(m[key])
        if how == "element":
            if a.size == 0:
                m[key] = np.array([value])
                return
            wide = a.astype(np.float64 if isinstance(value, float) or abs(value) > 2**62 else np.int64)
            wide.flat[where % a.size] = value
            m[key] = wide
        elif how == "dtype":
            with np.errstate(all="ignore"):
                m[key] = a.astype(dtype)
        elif how == "shape":
            m[key] = np.zeros(shape, a.dtype)
        elif how == "drop":
            m.pop(key)
        else:
            m[key] = a[:0]
    return change


@st.composite
def json_change(draw):
    where = draw(st.sampled_from(["meta", "scenario"]))
    keys = sorted(_members()[where]) + ["extra"]
    key = draw(st.sampled_from(keys))
    if draw(st.booleans()) and key != "extra":
        def change(m: dict) -> None:
            m[where].pop(key, None)
        return change
    value = draw(hostile_json)

    def change(m: dict) -> None:
        m[where][key] = value
    return change


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(st.one_of(array_change(), json_change()), min_size=1, max_size=3))
def test_generated_hostile_recordings_end_in_0_or_2(capsys, tmp_path: Path, changes) -> None:
    members = _members()
    for change in changes:
        change(members)
    path = _write(tmp_path / "fuzz.npz", members)
    codes = _check(capsys, tmp_path, path)
    event(f"animate {codes[0]}, export {codes[1]}")  # --hypothesis-show-statistics: how many were accepted
    assert codes != [2, 0]  # export may refuse a seed or run other than the one asked for; never the reverse
    if codes[0] == 0:  # accepted: everything in it is finite and in range
        rec = Recording.load(path)
        assert np.isfinite(rec.positions).all() and np.isfinite(rec.times).all()
        assert rec.hops.max(initial=-1) <= rec.n_drones and (rec.route < rec.n_drones).all()
        assert math.isfinite(rec.target_start)
