"""Fleets from Python: ``raps fleet run``'s analyses and ``raps fleet ingest``'s days.

``run(manifest)`` returns a :class:`FleetResult` whose tables are the fleet report's CSVs
(same columns and units) as polars DataFrames: ``vehicles`` (per-vehicle results),
``standard`` (the one design for every vehicle), ``plan`` (the retrofit order: vehicles in
the order to retrofit them, with the cumulative budget and savings), ``options``,
``frontier`` and ``totals``. ``ingest(log)`` reads a telematics log into its days.
"""

from __future__ import annotations

from typing import Optional

from . import _frame, _raps


class FleetResult:
    """The fleet analyses' tables as DataFrames (see the module documentation)."""

    def __init__(self, tables: dict):
        self._tables = tables

    def table(self, name: str):
        return _frame(self._tables[name])

    @property
    def vehicles(self):
        return self.table("vehicles")

    @property
    def standard(self):
        return self.table("standard")

    @property
    def plan(self):
        """The retrofit order."""
        return self.table("plan")

    @property
    def options(self):
        return self.table("options")

    @property
    def frontier(self):
        return self.table("frontier")

    @property
    def totals(self):
        return self.table("totals")

    def to_dict(self) -> dict:
        """Every table as a list of row dicts."""
        return {k: _frame(v).to_dicts() for k, v in self._tables.items()}


def run(
    manifest: str,
    soc_step: float = 0.02,
    battery_budget: float = 5000.0,
    feasible_share: float = 1.0,
    budget: Optional[float] = None,
    backend: str = "auto",
) -> FleetResult:
    """Runs the fleet analyses of a fleet manifest (TOML), as ``raps fleet run`` does."""
    return FleetResult(
        _raps.fleet_run(str(manifest), soc_step, battery_budget, feasible_share, budget, backend)
    )


class Ingested:
    """A log's days: ``days`` (a list of :class:`raps.Cycle`, parked stretches cut) and
    ``stats`` (one row per day, the columns of ``fleet ingest``'s ``stats.csv``)."""

    def __init__(self, days, stats):
        self.days = days
        self._stats = stats

    @property
    def stats(self):
        return _frame(self._stats)

    def day_frames(self) -> dict:
        """Each day's 1 s speed trace as a DataFrame (``time_s``, ``speed_mps``)."""
        import polars as pl

        return {
            d.name: pl.DataFrame({"time_s": list(range(len(d.speed_mps))), "speed_mps": d.speed_mps})
            for d in self.days
        }


def ingest(log: str) -> Ingested:
    """Reads a telematics CSV or GPX log into days, as ``raps fleet ingest`` does."""
    days, stats = _raps.fleet_ingest(str(log))
    return Ingested(days, stats)
