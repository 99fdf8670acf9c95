"""Option groups shared by the subcommands, declared once: plain value options given as rows
(``declare``) and the slice of a state space (``slice_options``).  Pure argument work: nothing
here imports the numerics."""

from __future__ import annotations

import click


def declare(*rows):
    """The click options of ``rows``, in order, as one decorator.

    Each row is ``(flag, type, default, help)`` or ``(flag, dest, type, default, help)``: a
    ``--flag`` of that click type (``float``, ``click.IntRange(1, 100)``, ...) stored as
    ``dest`` (default: click's name of the flag), its default shown in the help unless it is
    None."""
    options = []
    for row in rows:
        flag, dest, kind, default, text = row if len(row) == 5 else (row[0], None, *row[1:])
        names = (flag,) if dest is None else (flag, dest)
        options.append(click.option(*names, type=kind, default=default,
                                    show_default=default is not None, help=text))

    def apply(f):
        for opt in reversed(options):
            f = opt(f)
        return f

    return apply


def slice_options(slice_help: str, fix_help: str):
    """``--slice X,Y`` (two state coordinates by name; the command reads them as ``slice_``)
    and ``--fix NAME=VALUE,...`` (repeatable: the coordinates off the slice), with the
    commands' own words of what the slice is for."""
    def apply(f):
        f = click.option("--fix", multiple=True, metavar="NAME=VALUE,...", help=fix_help)(f)
        return click.option("--slice", "slice_", default=None, metavar="X,Y",
                            help=slice_help)(f)

    return apply
