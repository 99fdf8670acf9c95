"""The storage frame of continuation results (branches and curves): a dataset whose attributes
carry the problem (``problem_*``, rebuilt by ``problem_from_attrs``) and a format tag."""

from __future__ import annotations

from ..storage import load_dataset
from .problem import MapProblem, problem_from_attrs


def problem_attrs(problem: MapProblem) -> dict:
    """The problem's attributes, prefixed ``problem_`` for a dataset's ``attrs``."""
    return {f"problem_{k}": v for k, v in problem.attrs().items()}


def open_result(path, what: str, fmt: str):
    """Open a stored ``what`` ("branch", "curve") at ``path``; check its format tag ``fmt``.

    Returns ``(dataset, attrs, problem, data)``: ``data`` the data variables as arrays.
    """
    ds = load_dataset(path, what)
    return (ds,) + read_result(ds, fmt)


def read_result(ds, fmt: str):
    """``(attrs, problem, data)`` of a dataset in the format ``fmt`` (ValueError otherwise)."""
    attrs = dict(ds.attrs)
    if attrs.get("format") != fmt:
        raise ValueError(f"not a {fmt.split('/')[0]} dataset (format {attrs.get('format')!r})")
    problem = problem_from_attrs({k[len("problem_"):]: v for k, v in attrs.items()
                                  if k.startswith("problem_")})
    return attrs, problem, {k: ds[k].values for k in ds.data_vars}
