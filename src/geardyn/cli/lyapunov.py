"""``geardyn lyapunov``: the Lyapunov spectrum of one trajectory of any model."""

from __future__ import annotations

import click

from .common import (
    any_model_options,
    emit,
    ensure_out,
    json_option,
    model_dict,
    model_line,
    out_option,
    start_state,
    status_fields,
    transient_option,
    y0_option,
)


@click.command("lyapunov", epilog="\b\nExamples:\n"
               "  geardyn lyapunov --b 0.6 --omega 1.5 --periods 4000\n"
               "  geardyn lyapunov --omega 0.61 --y0 0.8,0 --json\n"
               "  geardyn lyapunov --model two_clearance --y0 0.3,0.1,-0.2,0.4")
@any_model_options
@y0_option
@click.option("--periods", type=click.IntRange(1, 10_000_000), default=2000, show_default=True,
              help="averaging periods (QR renormalisation every period)")
@transient_option(500)
@out_option(help_text="also write lyapunov.json (with the convergence history) here")
@json_option
def lyapunov_cmd(model, y0, periods, transient, out, as_json):
    """All Lyapunov exponents (per unit tau, largest first) of one trajectory of any model,
    from the exact tangent dynamics of the stroboscopic map (QR every period), with their sum
    (Liouville: the mean trace of A, plus 2 ln r per impact); the gear pair also prints its
    sum-rule error against -2 zeta cos(beta) and its impact counts."""
    from ..lyapunov import lyapunov
    from ..model import GearModel

    out = ensure_out(out)
    y = start_state(model, y0, "--y0")
    if not isinstance(model, GearModel):
        return _spectrum(model, y, periods, transient, out, as_json)
    res = lyapunov(model, list(y), periods=periods, transient=transient,
                   max_periods=max(periods, transient, 1))
    lle = float(res.exponents[0])
    status = {0: "ok", 1: "diverged", 2: "chattering"}.get(res.status, str(res.status))
    if res.status != 0:  # an unfinished trajectory is not classified
        verdict = f"unclassified: the trajectory {status}"
    else:
        verdict = "chaotic (lle > 5e-3)" if lle > 5e-3 else "not chaotic"
    data = {"model": model_dict(model), "y0": list(y), "exponents": res.exponents.tolist(),
            "lle": lle, "per_period": (res.exponents * res.period).tolist(),
            "sum_rule_error": res.sum_rule_error, "trace": res.trace, "periods": res.periods,
            "transient": res.transient, **status_fields(res.status), "p": res.p, "q": res.q,
            "y_end": res.y_end.tolist(), "classification": verdict}
    if out is not None:
        from ..storage import atomic_write_json
        from .common import _jsonable

        full = dict(data, history_periods=res.history_periods.tolist(),
                    history=res.history.tolist())
        atomic_write_json(out / "lyapunov.json", _jsonable(full))
        data["files"] = [str(out / "lyapunov.json")]
    text = "\n".join([
        f"Lyapunov exponents at {model_line(model)}",
        f"  lambda1 = {res.exponents[0]:+.6f}, lambda2 = {res.exponents[1]:+.6f} per unit tau "
        f"({verdict})",
        f"  sum rule: lambda1 + lambda2 - (-2 zeta cos beta) = "
        f"{res.exponents.sum() - res.trace:+.2e}",
        f"  {res.periods} periods averaged after {res.transient}; status {status}; impacts "
        f"p = {res.p}, q = {res.q}",
    ])
    emit(as_json, data, text)
    return 0 if res.status == 0 else 1


def _spectrum(model, y, periods, transient, out, as_json) -> int:
    """All d exponents of a model other than the gear pair (``geardyn.flow.lyapunov_flow``)."""
    from ..flow import STATUS_TEXT, lyapunov_flow

    ex, status = lyapunov_flow(model, list(y), periods=periods, transient=transient)
    ok = status == 0
    verdict = (("chaotic (lle > 5e-3)" if ex[0] > 5e-3 else "not chaotic") if ok else
               f"unclassified: {STATUS_TEXT.get(status, status)}")
    data = {"model": model_dict(model), "y0": list(y), "exponents": ex.tolist(),
            "lle": float(ex[0]), "sum": float(ex.sum()), "periods": periods,
            "transient": transient, **status_fields(status), "classification": verdict}
    if out is not None:
        from ..storage import atomic_write_json
        from .common import _jsonable

        atomic_write_json(out / "lyapunov.json", _jsonable(data))
        data["files"] = [str(out / "lyapunov.json")]
    text = "\n".join([f"Lyapunov exponents of {model_line(model)}",
                      "  " + ", ".join(f"lambda{i + 1} = {v:+.6f}" for i, v in enumerate(ex))
                      + f" per unit tau ({verdict})",
                      f"  sum {ex.sum():+.6f}; {periods} periods averaged after {transient}"])
    emit(as_json, data, text)
    return 0 if ok else 1
