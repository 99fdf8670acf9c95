"""The continuation part of the seed study (its section 3.2, Figure 2).

``run_continuation_study(model, out_dir)`` follows, for each backlash ``b`` (default 0.6 and
0.2), the period-1 branch over ``Omega`` in [0.2, 2.0] from the permanent-contact orbit at the
low end, then every branch born at its period-doubling points (``follow_cascade``), and writes
into ``out_dir``: one ``.zarr`` file per branch, the bifurcation table (``.csv`` and ``.md``)
and a Figure-2-like diagram (``.png``) per ``b``.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

from ..models.gear import GearModel
from .branch import Branch
from .front import continuation
from .switching import follow_cascade
from .table import format_table, save_table, special_point_rows

#: the values the seed claims for b = 0.6 (section 3.2), to be compared, never tuned towards
SEED_CLAIMS_B06 = {"GR2-SN2": 0.512, "PD1": 1.106, "interval A": (0.567, 0.689),
                   "interval B": (1.058, 1.308)}


@dataclass
class StudyResult:
    """Per ``b``: the branches (period-1 first), the files written and the timings."""

    branches: dict = field(default_factory=dict)
    files: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)

    def table(self, b: float) -> list[dict]:
        return special_point_rows(self.branches[b])


def period_one_start(model: GearModel) -> list[float]:
    """A start guess for the period-1 orbit at low frequency: ``model.static_equilibrium``."""
    return list(model.static_equilibrium)


def run_continuation_study(model: GearModel | None = None, out_dir=".", *,
                           b_values=(0.6, 0.2), omega_range=(0.2, 2.0), max_period: int = 8,
                           options=None, verbose: bool = True, **overrides) -> StudyResult:
    """Run the continuation study and write branches, tables and figures to ``out_dir``."""
    from ..plots.branch import plot_branches

    model = GearModel.seed_study() if model is None else model
    os.makedirs(out_dir, exist_ok=True)
    res = StudyResult()
    lo, hi = omega_range
    for b in b_values:
        t0 = time.perf_counter()
        m = model.replace(b=float(b), Omega=float(lo))
        main = continuation(m, "Omega", period_one_start(m), float(hi), options=options,
                            **overrides)
        cascade = follow_cascade(main, max_period=max_period, options=options, **overrides)
        branches: list[Branch] = [main, *cascade]
        res.seconds[b] = time.perf_counter() - t0
        tag = f"b{b:g}".replace(".", "p")
        files = []
        for k, br in enumerate(branches):
            files.append(br.save(os.path.join(out_dir, f"branch_{tag}_{k:02d}_P{br.n}.zarr")))
        files.append(save_table(branches, os.path.join(out_dir, f"bifurcations_{tag}.csv")))
        files.append(save_table(branches, os.path.join(out_dir, f"bifurcations_{tag}.md")))
        fig_path = os.path.join(out_dir, f"continuation_{tag}.png")
        plot_branches(branches, fig_path,
                      title=f"b = {b:g}: periodic orbits in Omega (stable solid, unstable dashed)")
        files.append(fig_path)
        res.branches[b] = branches
        res.files[b] = files
        if verbose:
            print(f"b = {b:g}: {len(branches)} branches in {res.seconds[b]:.2f} s")
            for br in branches:
                print(f"  P{br.n} [{br.param.min():.4f}, {br.param.max():.4f}] "
                      f"{len(br)} points, end: {br.end_reason}")
            print(format_table(special_point_rows(branches), "text"))
    return res
