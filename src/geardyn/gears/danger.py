"""Danger zones of a design map along the speed axis (the seed's section 4 in rpm).

Along one row (the design backlash) the maximal runs of speeds flagged for chaos, coexisting
attractors, double-sided impacts or divergence (``DANGER_REASONS``), merged over the reasons
and over gaps narrower than ``merge_rpm``; each zone gives the flagged grid speeds and the band
to the neighbouring clean speeds (the resolution uncertainty).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from ..diagram.classify import CHAOS_MARGIN
from .design_rows import row_arrays

#: the reasons a speed is flagged (``danger_zones(reasons=...)``)
DANGER_REASONS = ("chaos", "coexistence", "double-sided", "divergent")


@dataclass(frozen=True)
class DangerZone:
    """A speed interval to avoid (or pass quickly) at one backlash.

    ``rpm_lo`` / ``rpm_hi``: the first and last flagged grid speeds; ``band_lo`` / ``band_hi``:
    halfway to the neighbouring clean speeds (the axis ends when flagged up to the end);
    ``reasons``: the flags seen in the zone, with the sub-intervals per reason in ``parts``.
    """

    rpm_lo: float
    rpm_hi: float
    band_lo: float
    band_hi: float
    omega_lo: float
    omega_hi: float
    reasons: tuple
    parts: dict
    n_points: int

    def __str__(self) -> str:
        return (f"{self.rpm_lo:8.0f} - {self.rpm_hi:8.0f} rpm  (band {self.band_lo:.0f} - "
                f"{self.band_hi:.0f}; Omega {self.omega_lo:.3f} - {self.omega_hi:.3f}): "
                + ", ".join(self.reasons))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate(([idx[0]], idx[cuts + 1]))
    ends = np.concatenate((idx[cuts], [idx[-1]]))
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def danger_zones(ds, *, backlash_um: float | None = None, b: float | None = None,
                 reasons=("chaos", "coexistence", "double-sided", "divergent"),
                 merge_rpm: float = 0.0) -> list[DangerZone]:
    """Danger zones in rpm along the speed axis of a design map (see the module docstring).

    The row is the one nearest to ``backlash_um`` (or ``b``; default: the design backlash
    ``ds.attrs["design_backlash_um"]``, or the only row).  ``reasons`` picks the flags;
    zones separated by less than ``merge_rpm`` are merged.
    """
    for r in reasons:
        if r not in DANGER_REASONS:
            raise ValueError(f"unknown danger reason {r!r}; choose from {DANGER_REASONS}")
    if backlash_um is not None and b is not None:
        raise ValueError("give backlash_um= or b=, not both")
    if b is not None:
        j = int(np.argmin(np.abs(ds["b"].values - b)))
    else:
        target = ds.attrs.get("design_backlash_um") if backlash_um is None else backlash_um
        if target is None or ds.sizes["b"] == 1:
            j = 0
        else:
            j = int(np.argmin(np.abs(ds["backlash_um"].values - float(target))))
    row = ds.isel(b=j)
    rpm = row["rpm"].values
    om = row["Omega"].values
    var = {"chaos": "chaos", "coexistence": "coexistence", "double-sided": "double_sided",
           "divergent": "divergent"}
    flags = {r: row[var[r]].values.astype(bool) for r in reasons}
    anyf = np.zeros(rpm.size, dtype=bool)
    for f in flags.values():
        anyf |= f
    runs = _runs(anyf)
    merged: list[list[int]] = []
    for a, c in runs:
        if merged and rpm[a] - rpm[merged[-1][1]] <= merge_rpm:
            merged[-1][1] = c
        else:
            merged.append([a, c])
    zones = []
    n = rpm.size
    for a, c in merged:
        lo = rpm[0] if a == 0 else 0.5 * (rpm[a - 1] + rpm[a])
        hi = rpm[-1] if c == n - 1 else 0.5 * (rpm[c] + rpm[c + 1])
        parts = {}
        for r, f in flags.items():
            sub = f.copy()
            sub[:a] = False
            sub[c + 1:] = False
            pr = [(float(rpm[x]), float(rpm[y])) for x, y in _runs(sub)]
            if pr:
                parts[r] = pr
        zones.append(DangerZone(float(rpm[a]), float(rpm[c]), float(lo), float(hi),
                                float(om[a]), float(om[c]), tuple(parts), parts,
                                int(anyf[a:c + 1].sum())))
    return zones


def line_danger_zones(ds, rpm, *, chaos_margin: float = CHAOS_MARGIN, **kw) -> list[DangerZone]:
    """Danger zones (``danger_zones``, keyword arguments ``kw``) of one 1-D diagram over Omega at
    the pinion speeds ``rpm``: the gear engine's ``bifurcation_diagram`` of a ``GearModel`` or
    ``generic_row_diagram`` of another gear-pair model, reduced as a design-map row
    (``row_arrays``): the same zones a one-backlash ``design_map`` with these runs gives."""
    arr = row_arrays(ds, chaos_margin)
    flags = {k: (("b", "Omega"), np.asarray(arr[k], dtype=bool)[None])
             for k in ("chaos", "coexistence", "double_sided", "divergent")}
    one = xr.Dataset(flags, coords={"b": [0.0], "Omega": ds["Omega"].values,
                                    "rpm": ("Omega", np.asarray(rpm, dtype=float))})
    return danger_zones(one, **kw)


def format_danger_zones(zones, ds=None, *, detail: bool = True) -> str:
    """Printable table of danger zones (with the map's backlash when ``ds`` is given;
    ``detail``: a second line per zone with the speed intervals of each reason)."""
    lines = []
    if ds is not None:
        bl = ds.attrs.get("design_backlash_um")
        lines.append(f"danger zones at backlash {bl:g} um ({ds.attrs.get('backlash_kind')}), "
                     f"torque {ds.attrs.get('torque_Nm'):g} N m, speeds "
                     f"{float(ds['rpm'].min()):.0f}-{float(ds['rpm'].max()):.0f} rpm:")
    if not zones:
        lines.append("  none: single attractor, no chaos, no back-side impacts on the grid")
    for z in zones:
        lines.append(f"  {z}")
        if detail and len(z.parts) > 1:
            lines.append("      " + "; ".join(
                f"{r} " + ", ".join(f"{a:.0f}" if a == b else f"{a:.0f}-{b:.0f}" for a, b in p)
                for r, p in z.parts.items()))
    return "\n".join(lines)
