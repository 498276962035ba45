"""The example fleet from Python: run the fleet analyses of fleets/example.toml and print the
retrofit order (which vehicles to fit first, with the cumulative cost and saving; empty,
as `raps fleet run` says, when no vehicle pays back), and save
the tables under out/python/fleet/.

Run from the repository root:  python examples/python/fleet.py
"""

from pathlib import Path

import polars as pl

import raps

OUT = Path("out/python/fleet")


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    r = raps.fleet.run("fleets/example.toml")
    pl.Config.set_tbl_cols(12)
    pl.Config.set_tbl_rows(40)
    if r.plan.height == 0:
        # As `raps fleet run fleets/example.toml` says: at the shipped prices no vehicle of the
        # example fleet pays back within the horizon, so the order is empty.
        print("retrofit order: empty (no vehicle pays back within the horizon at these prices);")
        print("per vehicle:")
        print(r.vehicles)
    else:
        print("retrofit order:")
        print(r.plan)
    print("\nthe standard design (one design for every vehicle):")
    print(r.standard)
    for name in ("vehicles", "plan", "standard", "totals"):
        r.table(name).write_csv(OUT / f"{name}.csv")
    print(f"\nwrote {OUT}/vehicles.csv, plan.csv, standard.csv, totals.csv")


if __name__ == "__main__":
    main()
