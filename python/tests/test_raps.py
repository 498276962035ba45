"""raps from Python against the command line: the same JSON, CSV and Parquet, to the last
bit on the CPU backend; the exceptions and their messages; Parquet round trips through
polars and pyarrow."""

import csv
import json
import math
import struct

import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import raps
from conftest import ROOT

DESIGN = "EV12_8DA_A:2:0.70:0.75"
GRID = dict(banks=["EV12_8DA_A", "GBS_100AH_4S"], soc_step=0.1, backend="cpu")
GRID_FLAGS = ["--bank", "EV12_8DA_A", "--bank", "GBS_100AH_4S", "--soc-step", "0.1", "--backend", "cpu"]


def bits(x: float) -> int:
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def same_numbers(a, b, path="$"):
    """Equal JSON values, every float to the bit (NaN equal to NaN)."""
    assert type(a) is type(b) or {type(a), type(b)} <= {int, float}, f"{path}: {a!r} vs {b!r}"
    if isinstance(a, dict):
        assert a.keys() == b.keys(), f"{path}: keys differ: {set(a) ^ set(b)}"
        for k in a:
            same_numbers(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            same_numbers(x, y, f"{path}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert bits(float(a)) == bits(float(b)), f"{path}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"


def test_presets_and_cycles_are_the_shipped_ones(cli):
    assert "gmc_savana_2500" in raps.presets() and "thesis_like" in raps.presets()
    listing = cli("presets")
    for name in raps.presets() + raps.cycles():
        assert name in listing, name
    for name in raps.presets():
        raps.Vehicle.preset(name)


def test_simulate_equals_simulate_json(cli_json):
    r = raps.simulate("industry_partner", design=DESIGN)
    want = cli_json("simulate", "--cycle", "industry_partner", "--design", DESIGN, "--json")
    same_numbers(r.to_dict(), want)
    # The headline numbers of the issue: fuel, SOC and J.
    assert r.raps["fuel_l_per_day"] == want["raps"]["fuel_l_per_day"]
    assert r.raps["day"]["soc_final"] == want["raps"]["day"]["soc_final"]
    # (the money fields' names follow the library's serialisation; J is the objective)
    j = next(k for k in want["raps"]["costs"] if k.startswith("objective"))
    assert r.raps["costs"][j] == want["raps"]["costs"][j]
    assert r.ledger == want["raps"]["ledger"]
    # Without a design: the conventional van only.
    plain = raps.simulate(raps.Cycle.named("nycc"))
    same_numbers(plain.to_dict(), cli_json("simulate", "--cycle", "nycc", "--json"))
    assert plain.raps is None


def test_vehicle_set_uses_the_same_paths_and_checks_as_set(cli_json):
    v = raps.Vehicle.preset("ford_transit_250")
    v.set("vehicle.body.cargo_mass_kg", 500)
    r = raps.simulate("udds", vehicle=v, design=DESIGN)
    want = cli_json(
        "simulate", "--cycle", "udds", "--vehicle", "ford_transit_250",
        "--set", "vehicle.body.cargo_mass_kg=500", "--design", DESIGN, "--json",
    )
    same_numbers(r.to_dict(), want)
    with pytest.raises(raps.InputError) as e:
        v.set("vehicle.body.cargo_mass_kg", -5)
    assert isinstance(e.value, ValueError)
    assert "--set vehicle.body.cargo_mass_kg" in str(e.value)
    with pytest.raises(ValueError, match="vehicle.body.no_such_field"):
        v.set("vehicle.body.no_such_field", 1)
    # A refused value leaves the vehicle as it was.
    same_numbers(raps.simulate("udds", vehicle=v, design=DESIGN).to_dict(), want)


def test_errors_name_their_source(tmp_path):
    with pytest.raises(raps.InputError, match="not a shipped cycle"):
        raps.Cycle.named("no_such_cycle")
    with pytest.raises(OSError) as e:
        raps.Cycle.from_file(str(tmp_path / "missing.csv"))
    assert isinstance(e.value, raps.FileError) and "missing.csv" in str(e.value)
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,speed_mps\n0,0\n1,abc\n2,1\n")
    with pytest.raises(ValueError) as e:
        raps.Cycle.from_file(str(bad))
    assert "bad.csv:3" in str(e.value) and "speed_mps" in str(e.value)
    with pytest.raises(raps.InputError, match="design|bank"):
        raps.simulate("nycc", design="NO_BANK:2:0.7:0.75")
    veh = tmp_path / "van.toml"
    veh.write_text("[body]\ncargo_mass_kg = -1\n")
    with pytest.raises(ValueError, match="van.toml"):
        raps.Vehicle.from_toml(str(veh))


def test_cycle_from_arrays_equals_the_same_trace_file(tmp_path, cli_json):
    import numpy as np

    t = np.arange(0.0, 400.0)
    v = np.clip(8.0 * np.sin(t / 30.0), 0.0, None)
    g = np.full_like(t, 0.01)
    path = tmp_path / "trace.csv"
    with open(path, "w") as f:
        f.write("time_s,speed_mps,grade\n")
        for a, b, c in zip(t, v, g):
            f.write(f"{float(a)!r},{float(b)!r},{float(c)!r}\n")
    c = raps.Cycle.from_arrays(t, v, grade=g, name="trace")
    assert c.speed_mps == raps.Cycle.from_file(str(path)).speed_mps
    got = raps.simulate(c, design=DESIGN).to_dict()
    want = cli_json("simulate", "--cycle", path, "--design", DESIGN, "--json")
    same_numbers(got["raps"], want["raps"])
    with pytest.raises(raps.InputError, match="same length"):
        raps.Cycle.from_arrays(t, v[:-1])


def test_trace_equals_the_cli_trace(tmp_path, cli):
    out = tmp_path / "trace.csv"
    cli("simulate", "--cycle", "nycc", "--design", DESIGN, "--trace", out)
    want = pl.read_csv(out, infer_schema_length=0)
    got = raps.simulate("nycc", design=DESIGN, trace=True).trace
    assert got.columns == want.columns and got.height == want.height
    for name in ("t_start_s", "speed_kmh", "fuel_lph", "engine_rpm"):
        if name in want.columns:
            assert got[name].to_list() == [float(x) for x in want[name].to_list()]


def read_csv_rows(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        return header, list(r)


def test_sweep_equals_the_cli_csv_to_the_bit(tmp_path, cli):
    out = tmp_path / "s.csv"
    cli("sweep", "--cycle", "nycc", "--cycle", "hwfet", *GRID_FLAGS, "--out", out)
    header, rows = read_csv_rows(out)
    calls = []
    df = raps.sweep(["nycc", "hwfet"], progress=lambda d, t: calls.append((d, t)), chunk=50, **GRID)
    assert isinstance(df, pl.DataFrame)
    assert df.columns == header and df.height == len(rows)
    assert calls and calls[-1][0] == calls[-1][1] == df.height // 2
    schema = df.schema
    for j, name in enumerate(header):
        col = df[name].to_list()
        for i, row in enumerate(rows):
            text = row[j]
            if schema[name] == pl.Float64:
                assert bits(col[i]) == bits(float(text)) or (math.isnan(col[i]) and text == "nan"), (name, i)
            elif schema[name] == pl.Boolean:
                assert col[i] == (text == "1"), (name, i)
            else:
                assert str(col[i]) == text, (name, i)
    assert any(math.isinf(x) for x in df["payback_years"].to_list())
    pdf = df.to_pandas()
    assert list(pdf.columns) == header and len(pdf) == len(rows)


def test_progress_errors_and_bad_grids_raise(tmp_path):
    def stop(done, total):
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        raps.sweep("nycc", progress=stop, **GRID)
    with pytest.raises(raps.InputError, match="--soc-step"):
        raps.sweep("nycc", banks=["EV12_8DA_A"], soc_step=0.9, backend="cpu")
    with pytest.raises(raps.InputError, match="backend"):
        raps.sweep("nycc", banks=["EV12_8DA_A"], backend="tpu")


def test_parquet_round_trips_through_polars_and_pyarrow(tmp_path, cli):
    # Two shards written as Parquet by the CLI, merged to Parquet: what a single run gives.
    shards = []
    for k in range(2):
        p = tmp_path / f"s{k}.parquet"
        cli("sweep", "--cycle", "hwfet", *GRID_FLAGS, "--shard", f"{k}/2", "--out", p)
        shards.append(p)
    merged = tmp_path / "merged.parquet"
    cli("merge", "--out", merged, *shards)
    # `--format parquet` settles a name without an extension.
    single = tmp_path / "single.parquet"
    cli("sweep", "--cycle", "hwfet", *GRID_FLAGS, "--out", tmp_path / "single", "--format", "parquet")
    assert merged.read_bytes() == single.read_bytes()
    summary = json.loads((tmp_path / "merged.parquet.summary.json").read_text())
    assert summary["parquet"]["bytes"] == merged.stat().st_size

    df = raps.sweep("hwfet", **GRID)
    by_polars = pl.read_parquet(merged)
    assert by_polars.schema == df.schema
    assert by_polars.equals(df, null_equal=True)
    table = pq.read_table(merged)
    assert table.equals(raps.sweep("hwfet", arrow=True, **GRID))
    assert table.num_rows == summary["rows"]
    # pandas and DuckDB read the same file to the same values.
    import duckdb
    import pandas as pd

    by_pandas = pd.read_parquet(merged)
    assert by_pandas.equals(table.to_pandas())
    by_duckdb = duckdb.read_parquet(str(merged)).arrow()
    if hasattr(by_duckdb, "read_all"):  # newer DuckDB gives a record batch reader
        by_duckdb = by_duckdb.read_all()
    assert by_duckdb.num_rows == table.num_rows
    assert by_duckdb.column_names == table.column_names
    for name in ("index", "objective_money", "fuel_l_per_day", "feasible", "bank"):
        assert by_duckdb.column(name).to_pylist() == table.column(name).to_pylist(), name
    # And back: a DataFrame written by polars reads back equal.
    again = tmp_path / "again.parquet"
    df.write_parquet(again)
    assert pl.read_parquet(again).equals(df)
    # The CSV twin holds the same rows.
    twin = tmp_path / "twin.csv"
    cli("sweep", "--cycle", "hwfet", *GRID_FLAGS, "--out", twin)
    header, rows = read_csv_rows(twin)
    assert by_polars.height == len(rows)
    obj = by_polars["objective_money"].to_list()
    assert [bits(x) for x in obj] == [bits(float(r[header.index("objective_money")])) for r in rows]


SMALL = """
name = "small"
[economics]
fuel_price_per_l = 2.5
capital_budget_money = 9000
[[vehicle]]
id = "van"
preset = "gmc_savana_2500"
[[vehicle.days]]
route = "nycc"
days = 2
cargo_mass_kg = [300, 700]
[[vehicle]]
id = "pool"
preset = "ford_transit_connect"
count = 3
[[vehicle.days]]
route = "udds"
days = 1
"""


def test_fleet_run_tables_equal_the_report_csvs(tmp_path, cli):
    m = tmp_path / "fleet.toml"
    m.write_text(SMALL)
    out = tmp_path / "report"
    cli("fleet", "run", m, "--out", out, "--soc-step", "0.1", "--backend", "cpu")
    r = raps.fleet.run(str(m), soc_step=0.1, backend="cpu")
    for name in ("vehicles", "plan", "standard", "totals"):
        f = out / f"{name}.csv"
        header, rows = read_csv_rows(f)
        got = r.table(name)
        assert got.columns == header, name
        assert got.height == len(rows), name
        for j, col in enumerate(header):
            vals = got[col].to_list()
            for i, row in enumerate(rows):
                if got.schema[col] == pl.Float64 and row[j] != "":
                    assert bits(vals[i]) == bits(float(row[j])), (name, col, i)
    assert r.vehicles.height == 2


def test_fleet_ingest_equals_fleet_ingest(tmp_path, cli):
    log = ROOT / "fleets" / "example" / "van01_telematics.csv"
    out = tmp_path / "days"
    cli("fleet", "ingest", log, "--out", out)
    got = raps.fleet.ingest(str(log))
    header, rows = read_csv_rows(out / "stats.csv")
    stats = got.stats
    assert stats.columns == header and stats.height == len(rows) == len(got.days)
    for d in got.days:
        assert isinstance(d, raps.Cycle)
        _, trace = read_csv_rows(out / f"{d.name}.csv")
        assert [bits(x) for x in d.speed_mps] == [bits(float(r[1])) for r in trace]
    r = raps.simulate(got.days[0], design=DESIGN)
    assert r.conventional["fuel_l_per_day"] > 0


def test_sweep_reproduces_the_case_study_grid_optima():
    """The committed case study's grid optimum per bank (reports/case-study/optima.csv),
    to the cent, from raps.sweep on industry_partner."""
    header, rows = read_csv_rows(ROOT / "reports" / "case-study" / "optima.csv")
    want = {r[header.index("bank")]: r for r in rows
            if r[header.index("cycle")] == "industry_partner" and r[header.index("method")] == "grid"}
    df = raps.sweep("industry_partner", backend="cpu")
    best = (df.filter(pl.col("feasible")).sort(["objective_money", "index"])
            .group_by("bank", maintain_order=True).first())
    assert set(best["bank"].to_list()) == set(want)
    for b in best.iter_rows(named=True):
        w = want[b["bank"]]
        assert b["banks"] == int(w[header.index("banks")])
        assert f"{b['soc_low']:.4f}" == w[header.index("soc_low")]
        assert f"{b['soc_high']:.4f}" == w[header.index("soc_high")]
        assert f"{b['objective_money']:.2f}" == w[header.index("objective_money")]
