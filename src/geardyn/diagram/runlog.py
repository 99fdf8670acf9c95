"""The record of one call of a diagram or a plane, kept apart from its results.

The attrs of a diagram's or a plane's Dataset hold what the settings and the numerics determine
(every setting, the periods integrated, the version), so that two identical runs write
byte-identical files.  What one call did changes from one call to the next: its wall time
(``compute_seconds``), where it ran (``scheduler``, ``workers``), the store it used (``store``,
``""`` without one) and what it found there (``pieces_computed``, ``pieces_skipped``,
``pieces_resubmitted``, ``periods_this_call``, ``store_recomputed``).  That record travels with
the returned Dataset in its ``encoding`` (which the netCDF and zarr writers do not store) and is
read with ``run_record(ds)``; a Dataset read back from a file has none.  A design map
(``geardyn.gears.design.design_map``) counts its pieces as rows (``rows_computed``,
``rows_skipped``, ``rows_resubmitted``).
"""

from __future__ import annotations

__all__ = ["RUN_FIELDS", "attach_run", "run_record"]

#: the fields of a run record (``run_record``)
RUN_FIELDS = ("compute_seconds", "scheduler", "workers", "pieces_computed", "pieces_skipped",
              "pieces_resubmitted", "periods_this_call", "store", "store_recomputed",
              "rows_computed", "rows_skipped", "rows_resubmitted")
_KEY = "geardyn_run"


def attach_run(ds, record: dict):
    """Attach the run ``record`` (a dict of ``RUN_FIELDS``) to the Dataset ``ds``, beside its
    attrs; returns ``ds``.

    Raises
    ------
    ValueError
        a key of ``record`` is not one of ``RUN_FIELDS``.
    """
    unknown = sorted(set(record) - set(RUN_FIELDS))
    if unknown:
        raise ValueError(f"run record fields must be among {RUN_FIELDS}, got {unknown}")
    ds.encoding[_KEY] = dict(record)
    return ds


def run_record(ds) -> dict:
    """The run record of a Dataset returned by ``bifurcation_diagram``, ``parameter_plane`` or
    ``design_map``
    (see the module docstring): a dict of ``RUN_FIELDS``, empty for a Dataset read from a
    file."""
    return dict(ds.encoding.get(_KEY, {}))
