"""raps from Python: regenerative auxiliary power (anti-idling) systems for delivery vans.

The Rust library does every computation (``raps._raps``); this module turns its Arrow
record batches into DataFrames (polars by default; ``.to_pandas()`` where pandas is
installed) and its ``simulate --json`` document into dicts. Conventions follow FASTSim's
where they fit: constructors named for where the object comes from (``Vehicle.preset``,
``Vehicle.from_toml``, ``Cycle.named``, ``Cycle.from_file``, ``Cycle.from_arrays``) and
``to_dict()`` on results. Units are in every field name (``fuel_l_per_day``,
``objective_money``), as in the command line's JSON and CSV.

Errors are Python exceptions carrying the library's messages: :class:`InputError` (a
``ValueError``: the message names the file:line:field, the ``--set`` path or the argument),
:class:`FileError` (an ``OSError``) and :class:`RapsError` (a ``RuntimeError``) for the rest.
"""

from __future__ import annotations

import json
import os
from typing import Callable, Iterable, Optional, Union

# Headless: keep Mesa's device-select layer from probing for a Wayland display when a
# backend is picked (it prints spurious "XDG_RUNTIME_DIR is invalid" errors); the command
# line does the same.
os.environ.setdefault("NODEVICE_SELECT", "1")

from . import _raps  # noqa: E402
from ._raps import Cycle, FileError, InputError, RapsError, Vehicle

__all__ = [
    "Cycle",
    "FileError",
    "InputError",
    "RapsError",
    "SimResult",
    "Vehicle",
    "cycles",
    "presets",
    "simulate",
    "sweep",
]


def presets() -> list:
    """Names of the shipped vehicle presets (for ``Vehicle.preset``)."""
    return _raps.presets()


def cycles() -> list:
    """Names of the shipped drive cycles (for ``Cycle.named``)."""
    return _raps.cycles()


CycleLike = Union[Cycle, str]


def _cycle(c: CycleLike) -> Cycle:
    """A cycle, or a shipped name or path as the command line's ``--cycle`` takes it."""
    if isinstance(c, Cycle):
        return c
    if isinstance(c, str):
        return Cycle.named(c) if c in _raps.cycles() else Cycle.from_file(c)
    raise TypeError(f"cycle: expected a raps.Cycle, a shipped name or a path, found {type(c).__name__}")


def _frame(batches):
    """Arrow record batches as a polars DataFrame (numeric columns are not copied)."""
    import polars as pl
    import pyarrow as pa

    if not isinstance(batches, list):
        batches = [batches]
    table = pa.Table.from_batches(batches)
    return pl.from_arrow(table, rechunk=False)


class SimResult:
    """One simulated day: the conventional van and, for a design, the RAPS van.

    ``to_dict()`` is the ``raps simulate --json`` document (the same serialisation, made by
    the library); ``conventional`` and ``raps`` are its two vans, ``ledger`` the RAPS van's
    energy ledger (or the conventional one's without a design), and ``trace`` the per-second
    trace as a DataFrame when ``simulate(..., trace=True)``.
    """

    def __init__(self, text: str, trace_batch=None):
        self._text = text
        self._doc = json.loads(text)
        self._trace = trace_batch

    def to_dict(self) -> dict:
        """The ``simulate --json`` document (a fresh copy)."""
        return json.loads(self._text)

    def to_json(self) -> str:
        """The document as compact JSON text."""
        return self._text

    @property
    def conventional(self) -> dict:
        return self._doc["conventional"]

    @property
    def raps(self) -> Optional[dict]:
        return self._doc["raps"]

    @property
    def ledger(self) -> dict:
        van = self._doc["raps"] or self._doc["conventional"]
        return van["ledger"]

    @property
    def trace(self):
        if self._trace is None:
            raise ValueError("no trace: call raps.simulate(..., trace=True)")
        return _frame(self._trace)

    def __repr__(self) -> str:
        c = self._doc["conventional"]
        r = self._doc["raps"]
        s = f"SimResult({self._doc['cycle']['name']}: conventional {c['fuel_l_per_day']:.3f} L/day"
        if r:
            s += f"; {r['design_label']} {r['fuel_l_per_day']:.3f} L/day"
        return s + ")"


def simulate(
    cycle: CycleLike = "industry_partner",
    vehicle: Optional[Vehicle] = None,
    design: Optional[str] = None,
    trace: bool = False,
) -> SimResult:
    """Simulates one day, as ``raps simulate`` does.

    ``design`` is ``BANK:n:SOC_low:SOC_high`` (e.g. ``"EV12_8DA_A:2:0.70:0.75"``); without
    one only the conventional van runs. The GIL is released while the day is simulated.
    """
    text, batch = _raps.simulate(_cycle(cycle), vehicle, design, trace)
    return SimResult(text, batch)


def sweep(
    cycles: Union[CycleLike, Iterable[CycleLike]] = "industry_partner",
    vehicle: Optional[Vehicle] = None,
    banks: Optional[list] = None,
    soc_step: float = 0.02,
    soc_low_min: float = 0.0,
    soc_low_max: float = 0.95,
    soc_high_max: float = 1.0,
    banks_max: Optional[int] = None,
    battery_budget: float = 5000.0,
    backend: str = "auto",
    progress: Optional[Callable[[int, int], None]] = None,
    chunk: int = 16384,
    shard: Optional[str] = None,
    arrow: bool = False,
):
    """Every design of the grid on every cycle, as ``raps sweep --out`` writes them.

    Returns a polars DataFrame with the sweep CSV's columns and units (docs/sweep-csv.md),
    one row per (design, cycle); ``arrow=True`` returns the pyarrow Table instead. The
    evaluation runs with the GIL released; ``progress(done, total)`` is called after each
    chunk of designs. ``backend`` is ``"auto"``, ``"cpu"`` or ``"gpu"`` (the ``RAPS_*``
    variables apply as for the command line).
    """
    if isinstance(cycles, (str, Cycle)):
        cycles = [cycles]
    cs = [_cycle(c) for c in cycles]
    batches = _raps.sweep(
        cs,
        vehicle,
        banks,
        soc_step,
        soc_low_min,
        soc_low_max,
        soc_high_max,
        banks_max,
        battery_budget,
        backend,
        progress,
        chunk,
        shard,
    )
    if arrow:
        import pyarrow as pa

        return pa.Table.from_batches(batches)
    return _frame(batches)


from . import fleet  # noqa: E402  (needs the names above)
