"""Reading and writing per-run records, with the scenario and seed that made them."""

from __future__ import annotations

import json
import numbers
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import engine
from ._version import __version__
from .errors import SwarmscoutError, environment_error
from .outputs import check_output, check_outputs


def records_metadata(scenario: Any, seed: int) -> dict[str, str]:
    """The key-value metadata stored with written records: version, scenario (JSON) and seed."""
    return {
        "swarmscout.version": __version__,
        "swarmscout.scenario": json.dumps(scenario.model_dump()),
        "swarmscout.seed": str(seed),
    }


def write_records(records: pd.DataFrame, path: str | Path, scenario: Any, seed: int) -> Path:
    """Write records to .parquet (with the scenario, seed and version in its metadata) or .csv
    (with a sidecar ``NAME.csv.json``, never a file swarmscout did not write). Written to a
    temporary name first, then renamed."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = check_output(path, "--out")
    sidecar = sidecar_path(p)
    if p.suffix.lower() == ".csv":
        check_outputs(("--out", p), ("the records' sidecar", sidecar))
    if p.suffix.lower() == ".csv" and sidecar.exists() and not _is_sidecar(sidecar):
        raise SwarmscoutError(
            f"`{p}` would overwrite `{sidecar}`, its metadata sidecar, which holds something else",
            f"move `{sidecar}` away, or write the records under another name",
        )
    if p.parent.exists() and not p.parent.is_dir():
        raise SwarmscoutError(f"cannot write `{p}`: `{p.parent}` is not a folder", "give a path inside a folder")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_name(p.name + ".tmp")
        meta = records_metadata(scenario, seed)
        if p.suffix.lower() == ".parquet":
            table = pa.Table.from_pandas(records, preserve_index=False)
            table = table.replace_schema_metadata({**(table.schema.metadata or {}), **{k.encode(): v.encode() for k, v in meta.items()}})
            with open(tmp, "wb") as fh:  # a file object: pyarrow takes only UTF-8 path names
                pq.write_table(table, fh)
        elif p.suffix.lower() == ".csv":
            records.to_csv(tmp, index=False)
            sidecar.write_text(json.dumps(meta, indent=2))
        else:
            raise SwarmscoutError(f"`{p}` has an unknown extension", "use .parquet or .csv")
        os.replace(tmp, p)
    except OSError as err:
        try:
            p.with_name(p.name + ".tmp").unlink(missing_ok=True)
        except OSError:
            pass  # the folder itself is the problem
        raise environment_error(err, f"cannot write `{p}`", path=p) from None
    return p


def sidecar_path(path: Path) -> Path:
    """Where the scenario and seed of a .csv of records go: ``NAME.csv.json`` beside it."""
    return path.with_name(path.name + ".json")


def _is_sidecar(path: Path) -> bool:
    """Whether ``path`` is a sidecar swarmscout wrote (then it may be replaced)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and "swarmscout.version" in data


#: The pandas dtype of each kind of record column (``engine.record_schema()``), as
#: ``simulate`` returns them: a .csv keeps only text, these dtypes are restored on reading.
COLUMN_DTYPES: dict[str, str] = {"int": "int64", "optional_int": "Int64", "float": "float64", "bool": "bool"}

READ_HINT = "give a .parquet (or .csv) of per-run records, as `swarmscout run --out` or a sweep writes"


def read_records(path: str | Path) -> pd.DataFrame:
    """Read records written by [`write_records`][swarmscout.io.write_records] (or a sweep's runs.parquet).

    A .csv gives back the dtypes of the engine's columns (``engine.record_schema()``, and
    ``t_d``): the optional whole numbers (detector, hops) as pandas ``Int64``, with ``<NA>``
    where empty, the times as floats, ``immediate`` as bool; other columns are as pandas reads
    them."""
    p = Path(path)
    if not p.is_file():
        raise SwarmscoutError(f"records file `{p}` does not exist", READ_HINT)
    try:
        if p.suffix.lower() == ".csv":
            records = restore_dtypes(pd.read_csv(p))
        else:
            with p.open("rb") as fh:
                records = pd.read_parquet(fh)
    except SwarmscoutError as err:
        raise SwarmscoutError(f"cannot read records `{p}`: {err.message}", READ_HINT) from None
    except Exception as err:  # pyarrow raises several types
        raise SwarmscoutError(f"cannot read records `{p}`: {err}", READ_HINT) from None
    check_records(records, f"records `{p}`")
    return records


def check_records(records: pd.DataFrame, source: str) -> None:
    """Refuse records whose engine columns (``engine.record_schema()``, and ``t_d``) are not
    what ``simulate`` writes: numbers (no text), and no infinity (a time that never happened
    is empty, NaN)."""
    columns = [(name, kind) for name, kind, _ in engine.record_schema()] + [("t_d", "float")]
    for name, kind in columns:
        if name not in records.columns or kind == "bool":
            continue
        col = records[name]
        if not pd.api.types.is_numeric_dtype(col.dtype) or pd.api.types.is_bool_dtype(col.dtype):
            bad = next((v for v in col if not isinstance(v, numbers.Real) or isinstance(v, bool)), col.iloc[0])
            raise SwarmscoutError(f"{source}: column `{name}` holds `{bad!r}`, not a number",
                                  "the columns of per-run records are numbers (an empty time is NaN)")
        values = col.to_numpy(dtype=float, na_value=np.nan)
        inf = np.isinf(values)
        if inf.any():
            row = int(np.flatnonzero(inf)[0])
            raise SwarmscoutError(f"{source}: column `{name}` holds `{values[row]}` (row {row})",
                                  "record values are finite numbers (a time that never happened is empty, NaN)")


def restore_dtypes(records: pd.DataFrame) -> pd.DataFrame:
    """``records`` with the engine's columns (and ``t_d``) in the dtypes ``simulate`` gives them."""
    # simulate adds the float t_d to the engine's columns when the target's start depends on it
    columns = [(name, kind) for name, kind, _ in engine.record_schema()] + [("t_d", "float")]
    kinds = {name: kind for name, kind in columns if name in records}
    for col, kind in kinds.items():
        # astype(bool) would read a blank (NaN) as True
        if kind == "bool" and len(records) and records[col].dtype != bool:
            raise SwarmscoutError(f"column `{col}` holds values other than True and False")
    return records.astype({col: COLUMN_DTYPES[kind] for col, kind in kinds.items()})
