"""``geardyn lyapunov``: the Lyapunov spectrum of one trajectory of any model."""

from __future__ import annotations

import click

from . import common


@click.command("lyapunov", epilog="\b\nExamples:\n"
               "  geardyn lyapunov --b 0.6 --omega 1.5 --periods 4000\n"
               "  geardyn lyapunov --omega 0.61 --y0 0.8,0 --json\n"
               "  geardyn lyapunov --model two_clearance --y0 0.3,0.1,-0.2,0.4")
@common.any_model_options
@common.y0_option
@click.option("--periods", type=click.IntRange(1, 10_000_000), default=2000, show_default=True,
              help="averaging periods (QR renormalisation every period)")
@common.transient_option(500)
@common.out_option(help_text="also write lyapunov.json (with the convergence history) here")
@common.json_option
def lyapunov_cmd(model, y0, periods, transient, out, as_json):
    """All Lyapunov exponents (per unit tau, largest first) of one trajectory of any model,
    from the exact tangent dynamics of the stroboscopic map (QR every period), with their sum
    (Liouville: the mean trace of A, plus 2 ln r per impact); the gear pair also prints its
    sum-rule error against -2 zeta cos(beta) and its impact counts."""
    out = common.ensure_out(out)
    y = common.start_state(model, y0, "--y0")
    # the two front ends (the gear pair's ``lyapunov``, any model's ``lyapunov_flow``) give one
    # key set; the gear pair's adds its sum rule and impact counts
    data, history = (_gear_exponents if common.gear_engine(model) else _model_exponents)(
        model, y, periods, transient)
    if out is not None:
        from ..storage import atomic_write_json

        atomic_write_json(out / "lyapunov.json", common._jsonable(dict(data, **history)))
        data["files"] = [str(out / "lyapunov.json")]
    common.emit(as_json, data, lyapunov_text(model, data))
    return 0 if data["status_code"] == 0 else 1


def _verdict(lle: float, status: int) -> str:
    """Chaotic when the largest exponent exceeds 5e-3 per unit tau; an unfinished trajectory
    is not classified."""
    from ..flow import STATUS_TEXT

    if status != 0:
        return f"unclassified: {STATUS_TEXT.get(status, f'kernel status {status}')}"
    return "chaotic (lle > 5e-3)" if lle > 5e-3 else "not chaotic"


def _common_keys(model, y, ex, periods, transient, status) -> dict:
    return {"model": common.model_dict(model), "y0": [float(v) for v in y],
            "exponents": ex.tolist(), "lle": float(ex[0]), "sum": float(ex.sum()),
            "periods": int(periods), "transient": int(transient),
            **common.status_fields(status), "classification": _verdict(float(ex[0]), status)}


def _gear_exponents(model, y, periods, transient):
    """The gear pair's exponents (``geardyn.lyapunov``), its sum rule against the trace
    ``-2 zeta cos(beta)``, impact counts and convergence history (written with --out)."""
    from ..lyapunov import lyapunov

    res = lyapunov(model, list(y), periods=periods, transient=transient,
                   max_periods=max(periods, transient, 1))
    data = _common_keys(model, y, res.exponents, res.periods, res.transient, res.status)
    data.update(per_period=(res.exponents * res.period).tolist(),
                sum_rule_error=res.sum_rule_error, trace=res.trace, p=res.p, q=res.q,
                y_end=res.y_end.tolist())
    return data, {"history_periods": res.history_periods.tolist(),
                  "history": res.history.tolist()}


def _model_exponents(model, y, periods, transient):
    """All d exponents of any model (``geardyn.flow.lyapunov_flow``)."""
    from ..flow import lyapunov_flow

    ex, status = lyapunov_flow(model, list(y), periods=periods, transient=transient)
    return _common_keys(model, y, ex, periods, transient, status), {}


def lyapunov_text(model, data: dict) -> str:
    """The printed spectrum, one form for every model (from its JSON)."""
    lines = [f"Lyapunov exponents of {common.model_line(model)}",
             "  " + ", ".join(f"lambda{i + 1} = {v:+.6f}" for i, v in
                              enumerate(data["exponents"]))
             + f" per unit tau ({data['classification']})",
             f"  sum {data['sum']:+.6f}; {data['periods']} periods averaged after "
             f"{data['transient']}; status {data['status']}"]
    if "trace" in data:
        lines.append(f"  sum rule: sum - (-2 zeta cos beta) = {data['sum'] - data['trace']:+.2e}"
                     f"; impacts p = {data['p']}, q = {data['q']}")
    return "\n".join(lines)
