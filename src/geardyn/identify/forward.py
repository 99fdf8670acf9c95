"""The forward model of an identification: the matched folds and the run-up amplitudes as
functions of the parameters, with their parameter derivatives."""

from __future__ import annotations

import math

import numpy as np

from .. import continuation as _continuation
from ..continuation.problem import GearProblem
from ..continuation.sensitivity import EventSolveError, event_system
from ..models.gear import GearModel
from ..shooting import shoot
from ..stroboscopic import strobe

#: periods of transient at each speed of a model run-up
RUNUP_TRANSIENT = 150
#: homotopy halvings of one fold solve before it is given up
HOMOTOPY_TRIES = 12

_BRANCH_CACHE: dict = {}


class WorkCapReached(RuntimeError):
    """The fit has used up its work cap (Newton solves of the fold systems)."""


class RunUp:
    """Half peak-to-peak of y1 of the quasi-static run-up at the measured speeds.

    From the static equilibrium at the first speed, at each speed ``RUNUP_TRANSIENT`` periods of
    transient from the previous state, then the period-1 orbit ``P(y) = y`` by shooting; the
    derivative of the amplitude along ``dy/dp = -(DP - I)^-1 dP/dp`` by central differences."""

    def __init__(self, model, names, omegas):
        self.model, self.names, self.omegas = model, names, np.asarray(omegas, dtype=float)
        self.cache: dict = {}

    @staticmethod
    def _amp(model, y, w) -> float:
        ev = GearProblem(model, "Omega").evaluate(y, w, jacobian=False, details=True)
        if not ev.ok:
            raise EventSolveError(f"the map failed at Omega = {w:g}: {ev.message}")
        return 0.5 * (ev.y1_max - ev.y1_min)

    def _row(self, mw, values, y, w) -> list:
        jac = GearProblem(mw, "Omega").evaluate(y, w, details=False).jac
        row = []
        for p in self.names:
            v = float(values[p])
            dy = -np.linalg.solve(jac - np.eye(2), GearProblem(mw, p).dG_dmu(y, v))
            h = 1e-6 * max(1.0, abs(v))
            up = self._amp(mw.replace(**{p: v + h}), y + h * dy, w)
            dn = self._amp(mw.replace(**{p: v - h}), y - h * dy, w)
            row.append((up - dn) / (2 * h))
        return row

    def __call__(self, theta):
        key = tuple(np.asarray(theta, dtype=float).tolist())
        hit = self.cache.get(key)
        if hit is not None:
            return hit
        values = dict(zip(self.names, key, strict=True))
        model = self.model.replace(**values)
        y = np.array(model.replace(Omega=float(self.omegas[0])).static_equilibrium)
        vals, rows = [], []
        for w in self.omegas:
            mw = model.replace(Omega=float(w))
            y = strobe(mw, y, periods=RUNUP_TRANSIENT).y
            orb = shoot(mw, y)
            if not (orb.converged and orb.stable):
                raise EventSolveError(f"the run-up at {values} has no stable period-1 orbit at "
                                      f"Omega = {w:g} ({orb.message or 'unstable'})")
            y = orb.y0
            rows.append(self._row(mw, values, y, float(w)))
            vals.append(self._amp(mw, y, float(w)))
        out = (np.array(vals), np.array(rows).reshape(len(self.omegas), len(self.names)))
        if len(self.cache) > 64:
            self.cache.clear()
        self.cache[key] = out
        return out


def reference_branch(model: GearModel, omega_range):
    """The period-1 branch of ``model`` from the static equilibrium at ``omega_range[0]`` to
    ``omega_range[1]`` (cached per model and range)."""
    key = (model, omega_range)
    br = _BRANCH_CACHE.get(key)
    if br is None:
        m = model.replace(Omega=omega_range[0])
        br = _continuation(m, "Omega", list(m.static_equilibrium), omega_range[1])
        if len(_BRANCH_CACHE) > 16:
            _BRANCH_CACHE.clear()
        _BRANCH_CACHE[key] = br
    return br


def jump_events(branch) -> dict:
    """The folds of a period-1 branch where a sweep jumps: ``{"up": [...], "down": [...]}``
    (SN and GR-SN special points whose one side is stable; up: the stable side below)."""
    out = {"up": [], "down": []}
    for sp in branch.special_points:
        if sp.kind not in ("SN", "GR-SN") or not sp.located or "non-smooth" in sp.note:
            continue
        before_stable = not sp.label_before.startswith("U")
        after_stable = not sp.label_after.startswith("U")
        if before_stable == after_stable:
            continue
        i = sp.index if before_stable else min(sp.index + 1, len(branch) - 1)
        side = float(branch.param[i])
        if side == sp.value:
            continue
        out["up" if side < sp.value else "down"].append(sp)
    return out


class FoldForward:
    """The folds ``sps`` as functions of the parameters ``names`` (solved and differentiated).

    At ``theta`` each fold is the solution of its defining system (``P(y) = y``,
    ``det(DP - I) = 0``), found by Newton from the nearest solved one with the sensitivities as
    predictor, halving the step when Newton fails or leaves the fold (it must stay near the
    predictor and keep the orbit's impacts).  ``budget``: Newton solves left before
    ``WorkCapReached`` is raised (None: no cap).  ``reach``: per fold the lowest and highest
    Omega it was solved at, and ``box`` the range of the parameters it was solved at (what the
    fit explored)."""

    def __init__(self, sps, names, base_values):
        self.names = names
        self.systems = [event_system(sp) for sp in sps]
        self.labels = [sp.name or sp.kind for sp in sps]
        base = dict(zip(names, np.asarray(base_values, dtype=float).tolist(), strict=True))
        self.counts = [sy.evaluate(np.append(sp.y0, sp.value), base)[2]
                       for sy, sp in zip(self.systems, sps, strict=True)]
        self.solved = [[(np.array(base_values), np.append(sp.y0, sp.value))] for sp in sps]
        self.cache: dict = {}
        self.nsolve = 0
        self.newton = 0
        self.budget: int | None = None
        self.cap = 0
        self.reach = [[sp.value, sp.value] for sp in sps]
        self.box = np.tile(np.asarray(base_values, dtype=float)[:, None], (1, 2))

    def _step(self, k, cur_th, cur_u, target):
        """One homotopy step of fold ``k`` from ``(cur_th, cur_u)`` to ``target`` (raises
        ``EventSolveError`` when Newton fails or leaves the fold)."""
        sys_ = self.systems[k]
        if self.budget is not None:
            if self.budget <= 0:
                raise WorkCapReached(f"the fit used up its work cap of {self.cap} Newton "
                                     f"solves of the fold systems")
            self.budget -= 1
        self.newton += 1
        tv = dict(zip(self.names, target.tolist(), strict=True))
        cv = dict(zip(self.names, cur_th.tolist(), strict=True))
        du, _ = sys_.derivatives(cur_u, cv, self.names)
        u_pred = cur_u + du @ (target - cur_th)
        u_new = sys_.solve(u_pred, tv)
        near = np.max(np.abs(u_new - u_pred)) <= 0.5 * np.max(np.abs(u_pred - cur_u)) + 1e-6
        same = sys_.evaluate(u_new, tv)[2] == self.counts[k]
        if not (near and same):
            raise EventSolveError("Newton left the fold")
        return u_new

    def set_cap(self, cap: int | None) -> None:
        """Allow ``cap`` more Newton solves (None: no cap)."""
        self.budget = self.cap = cap

    def _solve(self, k, theta):
        hist = self.solved[k]
        th0, u0 = min(hist, key=lambda h: float(np.max(np.abs(h[0] - theta))))
        cur_th, cur_u, frac, u = th0, u0, 1.0, None
        for _ in range(HOMOTOPY_TRIES):
            target = theta if frac == 1.0 else cur_th + frac * (theta - cur_th)
            try:
                u_new = self._step(k, cur_th, cur_u, target)
            except (EventSolveError, np.linalg.LinAlgError):
                frac *= 0.5
                continue
            hist.append((np.array(target), u_new))
            if frac == 1.0:
                u = u_new
                break
            cur_th, cur_u, frac = np.array(target), u_new, 1.0
        values = dict(zip(self.names, theta.tolist(), strict=True))
        if u is None:
            raise EventSolveError(f"the fold {self.labels[k]} could not be followed to "
                                  f"{values}")
        if len(hist) > 32:
            del hist[1:-16]
        du, cond = self.systems[k].derivatives(u, values, self.names)
        value = float(u[-1])
        self.reach[k] = [min(self.reach[k][0], value), max(self.reach[k][1], value)]
        self.box[:, 0] = np.minimum(self.box[:, 0], theta)
        self.box[:, 1] = np.maximum(self.box[:, 1], theta)
        return value, du[-1], cond

    def __call__(self, theta, ks):
        """Values and parameter derivatives of the events ``ks`` at ``theta``."""
        theta = np.asarray(theta, dtype=float)
        key = tuple(theta.tolist())
        vals, rows = [], []
        for k in ks:
            hit = self.cache.get((key, k))
            if hit is None:
                v, d, _ = self._solve(k, theta)
                hit = (v, d)
                if len(self.cache) > 512:
                    self.cache.clear()
                self.cache[(key, k)] = hit
            vals.append(hit[0])
            rows.append(hit[1])
        self.nsolve += 1
        return np.array(vals), np.array(rows).reshape(len(ks), len(self.names))

    def value(self, theta, k) -> float:
        """The event ``k`` at ``theta``, NaN where it cannot be followed there."""
        try:
            return float(self(theta, (k,))[0][0])
        except EventSolveError:
            return math.nan


class Forward:
    """Every measurement's model value and derivatives: the jumps matched to the folds
    ``index`` (``cands[k] = (direction, special point)``), then the run-up amplitudes."""

    def __init__(self, model, names, theta0, cands, runup_omegas):
        self.names, self.n = names, len(names)
        self.cands = cands
        self.folds = FoldForward([sp for _, sp in cands], names, theta0)
        self.runup = RunUp(model, names, runup_omegas) if runup_omegas is not None else None

    def __call__(self, th, index):
        vals, rows = self.folds(th, index) if index else (np.empty(0), np.empty((0, self.n)))
        if self.runup is not None:
            va, ra = self.runup(th)
            vals, rows = np.concatenate([vals, va]), np.vstack([rows, ra])
        return vals, rows

    def name(self, k) -> str:
        return self.cands[k][1].name
