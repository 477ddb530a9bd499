"""The package's layout: the exported callables, the one importer of the compiled engine."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import swarmscout

PACKAGE = Path(swarmscout.__file__).parent
EXPORTED_CALLABLES = ("simulate", "summarize", "record", "sweep", "Scenario", "load_scenario", "make_scenario")

_CHECK_EVERY_SUBMODULE_FIRST = """
import importlib, json, pkgutil
import swarmscout

# every module but the `python -m` entry points, which run the CLI when imported
names = sorted(m.name for m in pkgutil.walk_packages(swarmscout.__path__, "swarmscout.") if not m.name.endswith(".__main__"))
for name in names:
    importlib.import_module(name)
print(json.dumps({"modules": names, "callable": {n: callable(getattr(swarmscout, n)) for n in %r}}))
"""

_CHECK_FROM_IMPORT = """
import json
from swarmscout import record, simulate, summarize, sweep
import swarmscout.recording, swarmscout.simulation, swarmscout.metrics, swarmscout.sweeps.runner
import swarmscout.sweeps.spec as spec
print(json.dumps({"callable": [callable(f) for f in (record, simulate, summarize, sweep)],
                  "package": [callable(getattr(swarmscout, n)) for n in ("record", "simulate", "summarize", "sweep")],
                  "spec": spec.__name__}))
"""


def _run(code: str) -> dict:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_exported_names_are_callables_after_importing_every_submodule():
    res = _run(_CHECK_EVERY_SUBMODULE_FIRST % (EXPORTED_CALLABLES,))
    assert "swarmscout.sweeps.runner" in res["modules"] and "swarmscout.cli" in res["modules"]
    assert res["callable"] == {n: True for n in EXPORTED_CALLABLES}


def test_exported_names_are_callables_when_imported_first():
    res = _run(_CHECK_FROM_IMPORT)
    assert res["callable"] == [True] * 4
    assert res["package"] == [True] * 4
    assert res["spec"] == "swarmscout.sweeps.spec"


def test_the_exported_callables_are_the_documented_functions():
    from swarmscout.metrics import summarize
    from swarmscout.recording import record
    from swarmscout.simulation import simulate
    from swarmscout.sweeps import sweep

    assert (swarmscout.simulate, swarmscout.summarize, swarmscout.record, swarmscout.sweep) == (
        simulate, summarize, record, sweep,
    )
    assert set(swarmscout.__all__) >= set(EXPORTED_CALLABLES) | {"__version__", "SwarmscoutError"}


def _imports_core(path: Path) -> bool:
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if mod.endswith("_core") or any(alias.name == "_core" for alias in node.names):
                return True
        elif isinstance(node, ast.Import) and any(a.name.endswith("._core") for a in node.names):
            return True
    return False


def test_only_the_engine_module_imports_the_compiled_engine():
    importers = sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py") if _imports_core(p))
    assert importers == ["engine.py"]


def test_no_test_or_script_imports_the_compiled_engine_directly():
    root = PACKAGE.parent.parent
    files = [*(root / "tests").glob("*.py"), *(root / "scripts").glob("*.py")]
    assert [str(p.relative_to(root)) for p in files if _imports_core(p)] == []


def _package_modules() -> list[str]:
    """Every Python module of the package, by its dotted name (the compiled engine, a .so, is
    reached only through swarmscout.engine: see the tests above)."""
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def _layers_contract() -> dict:
    import tomllib

    config = tomllib.loads((PACKAGE.parent.parent / "pyproject.toml").read_text())
    contracts = [c for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]
    assert len(contracts) == 1
    return contracts[0]


def test_every_module_of_the_package_is_in_a_layer():
    contract = _layers_contract()
    assert contract["containers"] == ["swarmscout"] and contract["exhaustive"] is True
    layers = [{name.strip() for name in layer.replace(":", "|").split("|")} for layer in contract["layers"]]
    declared = set().union(*layers)
    modules = _package_modules()
    assert "swarmscout.io" in modules and "swarmscout.cli.viz" in modules and "swarmscout.sweeps.backends.slurm" in modules
    missing = [m for m in modules if m != "swarmscout" and m.split(".")[1] not in declared]
    assert missing == [], f"modules in no layer of pyproject.toml's layers contract: {missing}"
    # and no layer names a module that is gone
    children = {m.split(".")[1] for m in modules if m != "swarmscout"}
    assert declared == children


#: The longest a function of the package may be (lines, from `def` to its last line).
MAX_FUNCTION_LINES = 80


def test_no_function_of_the_package_is_longer_than_80_lines():
    long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name} ({lines} lines)")
    assert long == []


def test_only_the_engine_module_decodes_the_engine_s_arrays():
    # the engine hands over numpy arrays of their own type and shape; a module that decodes
    # bytes itself (np.frombuffer with a dtype of its own) would drift from the engine's layout
    decoders = sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py") if "frombuffer" in p.read_text())
    assert [d for d in decoders if d != "engine.py"] == []
