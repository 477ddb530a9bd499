"""Property test: scenarios and command lines generated from the schema, valid and invalid.

Every call either succeeds (0) or is a user error (2) whose message names the offending field
or option; never a bug (3), a crash (1, 134) or a call past its time limit.
"""

from __future__ import annotations

import math
import time

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmscout import engine
from swarmscout.cli import main
from swarmscout.scenario import Scenario

FIELDS = Scenario.model_fields
#: Small missions, so that a valid call takes milliseconds.
SMALL = {"mission_time": 60.0, "drones": 3}


#: The engine's declaration of each field (kind, choices, bounds): the strategies read it.
SCHEMA = {f["name"]: f for f in engine.schema()}


def _number(field: dict) -> st.SearchStrategy[str]:
    """Numbers for a declared numeric field: inside its bounds, and its bounds themselves."""
    lo = -10.0 if field["min"] is None else field["min"]
    hi = 5000.0 if field["max"] is None else min(field["max"], max(lo, 0.0) + 5000.0)
    inside = st.integers(int(lo), int(hi)) if field["kind"] == "integer" else st.floats(lo, hi, allow_nan=False)
    return st.one_of(inside, st.sampled_from([lo, hi])).map(lambda v: str(int(v)) if field["kind"] == "integer" else repr(float(v)))


def _value(name: str) -> st.SearchStrategy[str]:
    """A TOML value for ``name``: plausible for its declared kind, or hostile."""
    hostile = st.sampled_from(["nan", "inf", "-1", "0", "1e-300", "1e300", '"x"', "[]", "[1, 2]", "true", "{}", "-0.0"])
    field = SCHEMA.get(name)
    if field is None:  # the Python-own fields (the altitude)
        good = st.floats(0, 600, allow_nan=False).map(repr)
    elif field["kind"] in ("choice", "text"):
        good = st.sampled_from([f'"{v}"' for v in (*field["choices"], "bogus")])
    elif field["kind"] == "per_drone":
        good = st.lists(st.floats(0, 100, allow_nan=False), min_size=3, max_size=3).map(lambda v: "[" + ", ".join(map(repr, v)) + "]")
    elif field["kind"] == "bool":
        good = st.sampled_from(["true", "false"])
    else:
        good = _number(field)
    return st.one_of(good, hostile)


def test_the_strategies_cover_every_field() -> None:
    # every field of Scenario is the engine's, but for the Python-own altitude
    assert set(FIELDS) - set(SCHEMA) == {"altitude"} and set(SCHEMA) <= set(FIELDS)


assignment = st.sampled_from(sorted(FIELDS)).flatmap(lambda n: _value(n).map(lambda v: f"{n}={v}"))

common = st.fixed_dictionaries(
    {
        "sets": st.lists(assignment, min_size=0, max_size=3),
        "runs": st.sampled_from(["1", "3", "0", "-2", "x", "1e3", "100000000000000000000"]),
        "seed": st.sampled_from(["0", "7", "-1", "18446744073709551616"]),
        "td": st.sampled_from(["30", "30,60", "0", "-5", "nan", "", "abc", "1e9"]),
        "threads": st.sampled_from([None, "1", "0", "-3", "100000"]),
    }
)


def _named(err: str, args: list[str]) -> bool:
    """Whether the message names a field or option of the call."""
    words = {a.split("=")[0] for a in args if "=" in a} | {a.lstrip("-") for a in args if a.startswith("--")}
    words |= {"target duration", "t_d"}
    words -= {"set", "json", "q", ""}
    low = err.lower()
    return any(f"{w.lower()}:" in low or f"'--{w.lower()}'" in low or f"{w.lower()} " in low for w in words)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(common)
def test_run_succeeds_or_is_a_named_user_error(capsys, call) -> None:
    args = ["run", "-q", "--json", "--runs", call["runs"], "--seed", call["seed"], "--td", call["td"]]
    for k, v in SMALL.items():
        args += ["--set", f"{k}={v}"]
    for s in call["sets"]:
        args += ["--set", s]
    if call["threads"] is not None:
        args += ["--threads", call["threads"]]
    t0 = time.perf_counter()
    code = main(args)
    took = time.perf_counter() - t0
    _, err = capsys.readouterr()
    assert code in (0, 2), (args, code, err)
    if code == 2:
        assert _named(err, args), (args, err)
        assert "internal error" not in err and "Traceback" not in err
    assert took < 20, (args, took)


plot_call = st.fixed_dictionaries(
    {
        "kind": st.sampled_from(["coverage", "routes", "cdf", "missed", "bogus"]),
        "out": st.sampled_from(["p.png", "p.svg", "p.txt", "missing/p.png"]),
        "td": st.sampled_from([None, "30", "-5", "nan", "0"]),
        "runs": st.sampled_from(["1", "0", "-1"]),
    }
)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(plot_call)
def test_plot_succeeds_or_is_a_named_user_error(capsys, tmp_path, call) -> None:
    records = tmp_path / "r.parquet"
    if not records.exists():
        assert main(["run", "-q", "--runs", "5", "--set", "mission_time=60", "--out", str(records)]) == 0
        capsys.readouterr()
    args = ["plot", call["kind"], "-o", str(tmp_path / call["out"]), "--runs", call["runs"],
            "--set", "mission_time=60", "--set", "drones=3"]
    if call["kind"] in ("cdf", "missed"):
        args += ["--records", str(records)]
    if call["td"] is not None:
        args += ["--td", call["td"]]
    code = main(args)
    _, err = capsys.readouterr()
    assert code in (0, 2), (args, code, err)
    if code == 2:
        # the option, or its value (the output path, the plot's kind), is named
        named = _named(err, args) or any(v in err for v in (call["kind"], call["out"], call["td"] or "\0", call["runs"]))
        assert "internal error" not in err and named, (args, err)


def test_a_generated_call_is_not_always_refused(capsys) -> None:
    # guards the property tests against a schema or strategy that only ever errs
    assert main(["run", "-q", "--json", "--runs", "2", "--set", "mission_time=60", "--set", "drones=3"]) == 0
    assert math.isfinite(FIELDS["mission_time"].default)


def _sweep_value(name: str) -> st.SearchStrategy[str]:
    one = _value(name)
    return st.one_of(one, st.lists(one, min_size=1, max_size=3).map(lambda v: "[" + ", ".join(v) + "]"))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(st.sampled_from(sorted(FIELDS)), min_size=0, max_size=3, unique=True).flatmap(
    lambda names: st.tuples(*[_sweep_value(n).map(lambda v, n=n: f"{n} = {v}") for n in names])),
    st.sampled_from(["runs = 2", "runs = 0", "runs = 2\ntask_runs = 1", "runs = -1", 'runs = "x"']),
    st.sampled_from(["[30]", "[30, 60]", "[]", "[-1]", "[30, 30]"]))
def test_sweep_files_succeed_or_are_named_user_errors(capsys, tmp_path, lines, runs, tds) -> None:
    f = tmp_path / "sw.toml"
    body = "\n".join(f"{k} = {v}" for k, v in SMALL.items() if not any(line.startswith(k + " ") for line in lines))
    f.write_text(f"[sweep]\n{runs}\ntarget_durations = {tds}\n[scenario]\n{body}\n" + "\n".join(lines) + "\n")
    t0 = time.perf_counter()
    code = main(["sweep", str(f), "-q"])
    _, err = capsys.readouterr()
    assert code in (0, 2), (f.read_text(), code, err)
    if code == 2:
        text = f.read_text()
        assert "internal error" not in err and ("sweep" in err or any(n in err for n in FIELDS)), (text, err)
    assert time.perf_counter() - t0 < 30
