"""Python overhead on a large sweep: `raps.sweep` (rows into a polars DataFrame through Arrow
record batches) against `raps sweep --out FILE.csv` (rows into a CSV file) on the same grid,
the same backend and the same threads.

    python python/bench_overhead.py [--designs 100000] [--cycle nycc] [--repeat 3]

The grid is every bank on SOC steps chosen so that it holds at least `--designs` designs; the
best of `--repeat` runs of each is reported, with the overhead (Python time / CLI time − 1).
The binary is $RAPS_BIN, else $CARGO_TARGET_DIR/release/raps, else target/release/raps.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import raps

ROOT = Path(__file__).resolve().parents[1]


def binary() -> Path:
    if os.environ.get("RAPS_BIN"):
        return Path(os.environ["RAPS_BIN"])
    return Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "raps"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--designs", type=int, default=100_000)
    ap.add_argument("--cycle", default="nycc")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--backend", default="cpu")
    a = ap.parse_args()
    # The coarsest step (of a few) whose grid of banks_max 6 holds enough designs.
    step, banks_max = None, 6
    for s in (0.02, 0.015, 0.01, 0.0075, 0.005):
        n = raps.sweep(a.cycle, soc_step=0.5, backend="cpu").height  # warm-up, tiny
        df = raps.sweep(a.cycle, soc_step=s, banks_max=banks_max, backend=a.backend, shard="0/100000")
        total = int(df["index"].max() or 0) if df.height else 0
        del n
        # shard 0 of 100000 holds designs 0..T/100000: estimate T from its size.
        est = (df.height * 100_000)
        if est >= a.designs or s == 0.005:
            step = s
            break
    flags = ["--cycle", a.cycle, "--soc-step", str(step), "--banks-max", str(banks_max), "--backend", a.backend]
    env = dict(os.environ, NODEVICE_SELECT="1")
    env.pop("RUST_BACKTRACE", None)
    cli_times, py_times, rows = [], [], 0
    with tempfile.TemporaryDirectory() as d:
        for i in range(a.repeat):
            out = Path(d) / f"s{i}.csv"
            t = time.perf_counter()
            subprocess.run([str(binary()), "sweep", *flags, "--out", str(out)], check=True,
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            cli_times.append(time.perf_counter() - t)
            t = time.perf_counter()
            df = raps.sweep(a.cycle, soc_step=step, banks_max=banks_max, backend=a.backend)
            py_times.append(time.perf_counter() - t)
            rows = df.height
            del df
    c, p = min(cli_times), min(py_times)
    print(f"cycle {a.cycle}, SOC step {step}, banks_max {banks_max}: {rows} designs")
    print(f"raps sweep --out CSV : best {c:.3f} s of {[round(x, 3) for x in cli_times]}")
    print(f"raps.sweep DataFrame : best {p:.3f} s of {[round(x, 3) for x in py_times]}")
    print(f"overhead             : {100 * (p / c - 1):+.2f} %")
    sys.exit(0)


if __name__ == "__main__":
    main()
