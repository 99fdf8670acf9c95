"""The seed study's basin analysis (section 3.3): census per Omega and the claimed trends.

``run_basin_study(model, omegas, out_dir)`` computes, for the ``phi = pi`` preset with
``b = 0.6`` by default, the basins at the seed's frequencies (interval A: 0.56, 0.61, 0.65;
interval B: 1.20, 1.22, 1.24) with attractors matched across each interval, the saddles and
their stable manifolds, a recurrence cross-check of the cell-mapping labels (an agreement below
``mappers.AGREEMENT_WARN`` is a warning, with the result's own warnings in
``cross_check[Omega]["warnings"]``), the basin entropy and the uncertainty exponent, and tests
the seed's trend claims against the numbers:

* interval A: the 1-0-0 basin shrinks, the 1-1-1 basin contracts, the 1-1-0 basin expands as
  Omega increases;
* interval B: the period-4 basin grows at the expense of the period-2 basin(s).

A step of a trend *agrees* when the fraction moves in the claimed direction by more than
``z`` combined binomial standard errors, *disagrees* when it moves the other way by more than
that, and is *inconclusive* otherwise.  The seed's numbers are claims under test: nothing here
is tuned towards them.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..models.gear import GearModel
from .attractors import AttractorRegistry
from .continuation import BasinContinuation, basin_continuation
from .core import DEFAULT_WINDOW, basins, exact_mapper
from .grid import Grid
from .mappers import AGREEMENT_WARN
from .measures import uncertainty_exponent

SEED_OMEGAS = (0.56, 0.61, 0.65, 1.20, 1.22, 1.24)
INTERVAL_A = (0.56, 0.61, 0.65)
INTERVAL_B = (1.20, 1.22, 1.24)

#: the seed's trend claims: (name, interval, selector of attractor labels, direction)
CLAIMS = (
    ("A: 1-0-0 basin shrinks", "A", lambda lab: lab == "1-0-0", -1),
    ("A: 1-1-1 basin contracts", "A", lambda lab: lab == "1-1-1", -1),
    ("A: 1-1-0 basin expands", "A", lambda lab: lab == "1-1-0", +1),
    ("B: period-4 basin grows", "B", lambda lab: lab.split("-")[0] == "4", +1),
    ("B: period-2 basin shrinks", "B", lambda lab: lab.split("-")[0] == "2", -1),
)


@dataclass
class TrendCheck:
    claim: str
    omegas: list
    fractions: list
    standard_errors: list
    steps: list  # per consecutive pair: "agrees" / "disagrees" / "inconclusive"
    verdict: str

    def as_dict(self):
        return dict(self.__dict__)


@dataclass
class BasinStudy:
    model: GearModel
    omegas: list
    census: dict  # omega -> list of {label, fraction, se, point, multipliers}
    trends: list[TrendCheck]
    cross_check: dict = field(default_factory=dict)  # omega -> SCM/recurrence agreement
    boundary: dict = field(default_factory=dict)  # omega -> entropy, uncertainty exponent
    saddles: dict = field(default_factory=dict)
    files: list = field(default_factory=list)
    continuations: dict = field(default_factory=dict, repr=False)
    timings: dict = field(default_factory=dict)

    def summary(self) -> str:
        lines = [f"# Basin census (b = {self.model.b:g}, phi = {self.model.phi:.4f})", ""]
        for om in self.omegas:
            rows = ", ".join(f"{r['label']} {100 * r['fraction']:.2f}% (+-{100 * r['se']:.2f})"
                             for r in self.census[om])
            lines.append(f"- Omega = {om:g}: {rows}")
            if om in self.cross_check:
                c = self.cross_check[om]
                lines.append(f"  SCM vs recurrence agreement {100 * c['agreement']:.2f}% "
                             f"({c['resolution']} grid)")
                for w in c.get("warnings", []):
                    lines.append(f"  warning: {w}")
            if om in self.boundary:
                bnd = self.boundary[om]
                lines.append(f"  basin entropy Sb = {bnd['Sb']:.3f}, Sbb = {bnd['Sbb']:.3f}; "
                             f"uncertainty exponent alpha = {bnd['alpha']:.3f} +- "
                             f"{bnd['alpha_se']:.3f} (boundary dimension {bnd['dimension']:.3f})")
            if om in self.saddles:
                sd = "; ".join(f"{s['label']} at ({s['point'][0]:.4f}, {s['point'][1]:.4f}) "
                               f"mu_u = {s['mu_u']:.3f}, boundary share "
                               f"{s['boundary_fraction']:.2f}" for s in self.saddles[om])
                lines.append(f"  saddles: {sd}")
        lines += ["", "# Seed trend claims", ""]
        for t in self.trends:
            fr = ", ".join(f"{100 * f:.2f}%" for f in t.fractions)
            lines.append(f"- {t.claim}: {t.verdict} (fractions {fr} at Omega = "
                         f"{', '.join(f'{o:g}' for o in t.omegas)}; steps {t.steps})")
        return "\n".join(lines)


def check_trend(claim, omegas, results, select, direction, z=2.0) -> TrendCheck:
    """Compare the summed basin fraction of the selected labels along ``omegas``."""
    fr, se = [], []
    for r in results:
        sel = [a for a in r.attractors if select(a.base_label)]
        f = sum(a.fraction for a in sel)
        n = r.grid.n_cells
        fr.append(f)
        se.append(float(np.sqrt(max(f * (1 - f), 1.0 / n) / n)))
    steps = []
    for k in range(len(fr) - 1):
        d = fr[k + 1] - fr[k]
        s = np.hypot(se[k], se[k + 1])
        if d * direction > z * s:
            steps.append("agrees")
        elif d * direction < -z * s:
            steps.append("disagrees")
        else:
            steps.append("inconclusive")
    if all(s == "agrees" for s in steps):
        verdict = "agrees"
    elif any(s == "disagrees" for s in steps):
        verdict = "disagrees" if all(s == "disagrees" for s in steps) else "partly disagrees"
    else:
        verdict = "inconclusive"
    return TrendCheck(claim, [float(o) for o in omegas], fr, se, steps, verdict)


def run_basin_study(model: GearModel | None = None, omegas=SEED_OMEGAS, out_dir="basin_study",
                    *, resolution=(400, 400), method: str = "scm", window=DEFAULT_WINDOW,
                    cross_check_resolution=(200, 200), uncertainty_samples: int = 1500,
                    manifolds: bool = True, formats=("png", "svg")) -> BasinStudy:
    """Run the basin study and write its files into ``out_dir`` (see module docstring).

    Files: ``basins_Omega_<v>.nc`` (xarray/netCDF) and ``.png``/``.svg`` per Omega,
    ``evolution_A`` / ``evolution_B`` figures, ``census.json`` and ``census.md``.
    """
    from ..plots.basins import basin_figure, evolution_figure

    model = GearModel.seed_study(b=0.6) if model is None else model
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    omegas = [float(o) for o in omegas]
    groups = {"A": [o for o in omegas if o < 0.9], "B": [o for o in omegas if o >= 0.9]}
    results, files, timings = {}, [], {}
    conts: dict[str, BasinContinuation] = {}
    for name, oms in groups.items():
        if not oms:
            continue
        t0 = time.perf_counter()
        cont = basin_continuation(model, "Omega", oms, window=window, resolution=resolution,
                                  method=method, saddles=True, manifolds=manifolds)
        timings[f"interval_{name}"] = time.perf_counter() - t0
        conts[name] = cont
        for om, r in zip(oms, cont.results, strict=True):
            results[om] = r
    census, cross, boundary, saddles = {}, {}, {}, {}
    for om in omegas:
        r = results[om]
        tag = f"Omega_{om:.3f}".replace(".", "p")
        files.append(str(r.save(out / f"basins_{tag}.nc")))
        fig, paths = basin_figure(r, out / f"basins_{tag}", formats)
        files += [str(p) for p in paths]
        import matplotlib.pyplot as plt

        plt.close(fig)
        census[om] = [{"label": a.label, "fraction": a.fraction, "se": a.fraction_se,
                       "point": a.point.tolist(), "period": a.period, "kind": a.kind,
                       "multipliers": None if a.multipliers is None else
                       [[float(m.real), float(m.imag)] for m in a.multipliers],
                       "lyapunov": a.lyapunov} for a in r.attractors if a.n_cells > 0]
        census[om].sort(key=lambda d: -d["fraction"])
        saddles[om] = [{"label": s.label, "point": s.points[0].tolist(), "mu_u": s.mu_u,
                        "mu_s": s.mu_s, "boundary_fraction": s.boundary_fraction,
                        "unstable_targets": [r.label_names().get(t, str(t))
                                             for t in s.unstable_targets]}
                       for s in r.saddles]
        # recurrence cross-check of the labels and boundary measures
        t0 = time.perf_counter()
        m = r.model
        rc = basins(m, window, cross_check_resolution, "recurrence", saddles=False,
                    seeds=np.vstack([a.points[:8] for a in r.attractors]))
        scm_small = basins(m, window, cross_check_resolution, "scm", saddles=False,
                           seeds=np.vstack([a.points[:8] for a in r.attractors]))
        a_lab = scm_small.label_grid()
        b_lab = rc.label_grid()
        agreement = float(np.mean(a_lab == b_lab))
        warn = list(r.warnings)
        if agreement < AGREEMENT_WARN:
            warn.append(f"SCM and recurrence (each cell's own trajectory) agree on only "
                        f"{100 * agreement:.1f}% of the {cross_check_resolution[0]}x"
                        f"{cross_check_resolution[1]} cross-check grid (below "
                        f"{100 * AGREEMENT_WARN:.0f}%)")
        cross[om] = {"agreement": agreement,
                     "resolution": f"{cross_check_resolution[0]}x{cross_check_resolution[1]}",
                     "recurrence_census": [(lab, f) for lab, f, _ in rc.census()],
                     "warnings": warn}
        reg = AttractorRegistry(m)
        for a in r.attractors:
            if a.orbit is not None:
                reg.add_periodic(a.orbit)
            elif a.kind == "chaotic":
                reg.add_chaotic(a.points)
        ue = uncertainty_exponent(exact_mapper(m, Grid.make(window, (100, 100)), reg),
                                  n_samples=uncertainty_samples)
        boundary[om] = {"Sb": r.entropy[0], "Sbb": r.entropy[1], "alpha": ue.alpha,
                        "alpha_se": ue.alpha_se, "dimension": ue.dimension,
                        "uncertain_fraction": ue.f.tolist(), "eps": ue.eps.tolist()}
        timings[f"checks_{om:g}"] = time.perf_counter() - t0
    trends = []
    for claim, grp, select, direction in CLAIMS:
        oms = [o for o in (INTERVAL_A if grp == "A" else INTERVAL_B) if o in results]
        if len(oms) >= 2:
            trends.append(check_trend(claim, oms, [results[o] for o in oms], select,
                                      direction))
    for name, cont in conts.items():
        fig, paths = evolution_figure(cont.results, out / f"evolution_{name}", formats,
                                      continuation=cont)
        files += [str(p) for p in paths]
        import matplotlib.pyplot as plt

        plt.close(fig)
    study = BasinStudy(model=model, omegas=omegas, census=census, trends=trends,
                       cross_check=cross, boundary=boundary, saddles=saddles, files=files,
                       continuations=conts, timings=timings)
    payload = {"model": {k: getattr(model, k) for k in ("zeta", "Wm", "We", "chi", "beta_deg",
                                                        "b", "phi")},
               "resolution": list(resolution), "method": method, "window": window,
               "census": {f"{k:g}": v for k, v in census.items()},
               "saddles": {f"{k:g}": v for k, v in saddles.items()},
               "cross_check": {f"{k:g}": v for k, v in cross.items()},
               "boundary": {f"{k:g}": v for k, v in boundary.items()},
               "trends": [t.as_dict() for t in trends], "timings": timings}
    (out / "census.json").write_text(json.dumps(payload, indent=2, default=float))
    (out / "census.md").write_text(study.summary() + "\n")
    study.files = files + [str(out / "census.json"), str(out / "census.md")]
    return study
