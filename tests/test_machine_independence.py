"""The same records on every machine: the engine's sines, arctangents, exponentials and
logarithms come from one pure-Rust implementation, not from the C library, whose last bits
depend on the CPU (glibc picks an FMA or a non-FMA code path at start-up) and on the C library.

The C library's choice is changed the way a user's machine would change it: glibc's tunables
hide CPU features from it, so it runs its code for older CPUs. The records must not move."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

from swarmscout import engine

#: scenarios whose records go through every transcendental function the engine calls: headings
#: (atan2, sin/cos), the log-distance and probabilistic radios (log10, pow, exp, log), imperfect
#: sensing and false alarms (exp, expm1), a moving target, the hybrid planner (hypot)
SCENARIOS = {
    "coverage": dict(drones=26),
    "connectivity": dict(planner="connectivity", drones=15, comm_range=600.0),
    "hybrid_probabilistic": dict(planner="hybrid", drones=12, radio="probabilistic", mission_time=1200.0),
    "log_distance": dict(planner="connectivity", drones=10, radio="log_distance", shadowing_sigma_db=4.0,
                         mission_time=1200.0),
    "sensing_false_alarms": dict(drones=10, detection_model="probabilistic", false_alarm_rate=1e-4,
                                 target_speed=2.0, mission_time=1200.0),
    "lawnmower": dict(planner="lawnmower", drones=8),
}

#: the code paths of glibc's maths functions a machine may take: none (this CPU's best), no FMA
#: and no AVX (CPUs before 2013), no AVX-512
CODE_PATHS = {
    "this CPU": None,
    "no FMA, no AVX": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX,-FMA4",
    "no AVX-512": "glibc.cpu.hwcaps=-AVX512F,-AVX512DQ,-AVX512VL",
}

DIGESTS = """
import hashlib, json, sys
from swarmscout import Scenario, simulate
for name, kw in json.loads(sys.argv[1]).items():
    df = simulate(Scenario(**kw), runs=int(sys.argv[2]), seed=3, threads=1)
    print(name, hashlib.sha256(df.to_csv(float_format="%.17g").encode()).hexdigest())
"""


def digests(tunables: str | None, runs: int) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "GLIBC_TUNABLES"}
    if tunables is not None:
        env["GLIBC_TUNABLES"] = tunables
    out = subprocess.run([sys.executable, "-c", DIGESTS, json.dumps(SCENARIOS), str(runs)], env=env,
                         capture_output=True, text=True, check=True, timeout=600).stdout
    return dict(line.split() for line in out.splitlines())


def test_records_do_not_depend_on_the_c_librarys_code_path():
    reference = digests(None, 300)
    assert set(reference) == set(SCENARIOS)
    for path, tunables in CODE_PATHS.items():
        if tunables is None:
            continue
        assert digests(tunables, 300) == reference, f"records differ on the code path '{path}'"


#: the C library's maths functions that the engine must not call
LIBM = {"sin", "cos", "tan", "sincos", "asin", "acos", "atan", "atan2", "hypot", "exp", "exp2", "expm1",
        "log", "log2", "log10", "log1p", "pow", "cbrt", "sinh", "cosh", "tanh"}


def test_the_compiled_engine_calls_no_maths_function_of_the_c_library():
    so = Path(engine._core().__file__)
    nm = subprocess.run(["nm", "-D", "--undefined-only", str(so)], capture_output=True, text=True, check=True).stdout
    imported = {re.split(r"@", line.split()[-1])[0] for line in nm.splitlines() if line.strip()}
    assert imported, "nm listed no imported symbol: the check would be empty"
    assert "memcpy" in imported or "malloc" in imported  # nm read the module's imports
    assert not (imported & LIBM), f"the engine imports {sorted(imported & LIBM)} from the C library"


def test_the_tunable_reaches_glibc():
    # the check above is only worth something if glibc reads the tunable: it lists it back
    ld = next((p for p in ("/lib64/ld-linux-x86-64.so.2", "/lib/ld-linux-aarch64.so.1") if Path(p).exists()), None)
    assert ld is not None, "no dynamic loader found"
    out = subprocess.run([ld, "--list-tunables"], capture_output=True, text=True).stdout
    assert "glibc.cpu.hwcaps" in out
