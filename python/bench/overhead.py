"""Python overhead on a large sweep: `raps.sweep` (rows into a polars DataFrame through Arrow
record batches) against `raps sweep --out FILE.csv` (rows into a CSV file) on the same grid,
the same backend and the same threads.

    python python/bench/overhead.py [--cycle nycc] [--soc-step 0.005] [--banks-max 6] [--repeat 3]

The default grid is every bank on 0.005 SOC steps up to 6 banks: 127,620 designs on nycc (a
short cycle, so the per-row costs weigh most). The best of `--repeat` runs of each is
reported, with the overhead (Python time / CLI time − 1).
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

ROOT = Path(__file__).resolve().parents[2]


def binary() -> Path:
    if os.environ.get("RAPS_BIN"):
        return Path(os.environ["RAPS_BIN"])
    return Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "raps"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cycle", default="nycc")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--soc-step", type=float, default=0.005)
    ap.add_argument("--banks-max", type=int, default=6)
    a = ap.parse_args()
    step, banks_max = a.soc_step, a.banks_max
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
