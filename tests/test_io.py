"""Record files: what `write_records` writes, `read_records` gives back, dtypes included."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from swarmscout import Scenario, engine, simulate
from swarmscout.errors import SwarmscoutError
from swarmscout.io import COLUMN_DTYPES, read_records, write_records


@pytest.fixture(scope="module")
def records() -> tuple[Scenario, pd.DataFrame]:
    # few drones, a short mission and a target that appears late: many runs never detect it
    # or never report it, so detector and hops hold <NA> beside whole numbers
    sc = Scenario(drones=3, mission_time=300.0, target_start="uniform")
    df = simulate(sc, 40, 2, target_durations=[100.0, 300.0], progress=False)
    return sc, df


def test_every_record_kind_has_the_dtype_simulate_gives(records) -> None:
    _, df = records
    schema = engine.record_schema()
    assert {kind for _, kind, _ in schema} <= set(COLUMN_DTYPES)
    for name, kind, _ in schema:
        assert str(df[name].dtype) == COLUMN_DTYPES[kind], name


def test_csv_and_parquet_read_back_equal_the_records(records, tmp_path: Path) -> None:
    sc, df = records
    assert df["detector"].isna().any() and df["detector"].notna().any()
    assert df["hops"].isna().any() and df["hops"].notna().any()
    write_records(df, tmp_path / "r.csv", sc, seed=2)
    write_records(df, tmp_path / "r.parquet", sc, seed=2)
    from_csv = read_records(tmp_path / "r.csv")
    from_parquet = read_records(tmp_path / "r.parquet")
    pd.testing.assert_frame_equal(from_csv, df, check_exact=True)
    pd.testing.assert_frame_equal(from_parquet, df, check_exact=True)
    assert str(from_csv["detector"].dtype) == str(from_csv["hops"].dtype) == "Int64"
    # with no row, a .csv is its header only: the dtypes still come back
    write_records(df.iloc[:0], tmp_path / "empty.csv", sc, seed=2)
    pd.testing.assert_frame_equal(read_records(tmp_path / "empty.csv"), df.iloc[:0])


def test_a_csv_keeps_the_columns_it_does_not_know(records, tmp_path: Path) -> None:
    sc, df = records
    swept = df.assign(point=3, planner="coverage", comm_range=500.0)
    write_records(swept, tmp_path / "s.csv", sc, seed=2)
    pd.testing.assert_frame_equal(read_records(tmp_path / "s.csv"), swept, check_exact=True)


def test_bad_record_files_are_named(records, tmp_path: Path) -> None:
    sc, df = records
    with pytest.raises(SwarmscoutError, match="does not exist"):
        read_records(tmp_path / "none.csv")
    (tmp_path / "bad.parquet").write_bytes(b"not parquet")
    with pytest.raises(SwarmscoutError, match="cannot read records"):
        read_records(tmp_path / "bad.parquet")
    blank = df.astype({"immediate": object})
    blank.loc[0, "immediate"] = None  # a blank cell would read as True
    blank.to_csv(tmp_path / "blank.csv", index=False)
    with pytest.raises(SwarmscoutError, match="`immediate` holds values other than True and False"):
        read_records(tmp_path / "blank.csv")


def test_plot_reads_a_csv_of_records_with_its_dtypes(records, tmp_path: Path, monkeypatch) -> None:
    from swarmscout.cli import main
    from swarmscout.viz import diagnostics

    sc, df = records
    write_records(df, tmp_path / "r.csv", sc, seed=2)
    seen: list[pd.DataFrame] = []
    monkeypatch.setattr(diagnostics, "cdf_plot", lambda frame, td=None, path=None: seen.append(frame))
    assert main(["plot", "cdf", "--records", str(tmp_path / "r.csv"), "-o", str(tmp_path / "cdf.png")]) == 0
    pd.testing.assert_frame_equal(seen[0], df, check_exact=True)
