"""The ``geardyn`` command line (click).

``main()`` is the console-script entry point.  Every bad input -- a usage error, a value that
fails validation (``ValueError`` / ``TypeError`` from geardyn), a malformed or invalid study
file, an unwritable output directory, a run directory holding other settings -- ends the
program with exactly one line ``geardyn: error: ...`` on stderr and exit code 2, never a
traceback.  Unexpected failures are one line too (exit code 1); set ``GEARDYN_DEBUG=1`` to see
the traceback.

Subcommands are imported when used (``geardyn --help`` stays fast).
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
import tomllib

import click

#: name -> (module, attribute); the modules import geardyn's numerics only when run
COMMANDS = {
    "orbit": ("geardyn.cli.orbit", "orbit"),
    "continue": ("geardyn.cli.continue_", "continue_cmd"),
    "diagram": ("geardyn.cli.diagram", "diagram"),
    "lyapunov": ("geardyn.cli.lyapunov", "lyapunov_cmd"),
    "basins": ("geardyn.cli.basins", "basins_cmd"),
    "simulate": ("geardyn.cli.simulate", "simulate"),
    "study": ("geardyn.cli.study", "study"),
    "reproduce": ("geardyn.cli.reproduce", "reproduce"),
    "report": ("geardyn.cli.report", "report"),
    "design": ("geardyn.cli.design", "design"),
    "nvh": ("geardyn.cli.nvh", "nvh"),
    "frf": ("geardyn.cli.frf", "frf"),
    "models": ("geardyn.cli.models", "models_cmd"),
    "plane": ("geardyn.cli.plane", "plane"),
    "curves": ("geardyn.cli.curves", "curves_cmd"),
    "runup": ("geardyn.cli.runup", "runup"),
    "identify": ("geardyn.cli.identify", "identify_cmd"),
    "plot": ("geardyn.cli.plot", "plot_cmd"),
}

#: click >= 8.2 raises this for a group called without a command (older versions print help)
_NO_ARGS_IS_HELP = getattr(click.exceptions, "NoArgsIsHelpError", ())


class LazyGroup(click.Group):
    def list_commands(self, ctx):
        return list(COMMANDS)

    def get_command(self, ctx, name):
        if name not in COMMANDS:
            return None
        mod, attr = COMMANDS[name]
        return getattr(importlib.import_module(mod), attr)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"],
                                              "max_content_width": 100})
@click.version_option(package_name="geardyn", prog_name="geardyn")
def cli():
    """geardyn: nonlinear dynamics of gear transmissions with backlash and of any forced
    piecewise-linear oscillator (clearances, impacts, sticking, dry friction).

    Exact non-smooth stroboscopic maps, periodic orbits by shooting, continuation through
    SN / PD / grazing bifurcations, multi-initial-condition bifurcation diagrams with Lyapunov
    exponents, basins of attraction, and the seed study end to end.  Every analysis takes the
    gear pair (the default, with its flags) or any shipped or user model: --model NAME --set
    name=value,...

    \b
    Examples:
      geardyn orbit --b 0.6 --omega 0.61 --phi pi --guess 0.8,0 --period 1
      geardyn continue --b 0.6 --omega 0.2 --to 2.0 --max-period 8 --out runs/cont
      geardyn diagram --b 0.6 --from 0.2 --to 2.0 --n 181 --out runs/diag
      geardyn reproduce --profile quick --out results/quick
      geardyn report results/quick
      geardyn design --out runs/design
    """


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _error(text: str) -> None:
    sys.stderr.write(f"geardyn: error: {_one_line(text)}\n")
    sys.stderr.flush()


def run(argv=None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = os.environ.get("GEARDYN_DEBUG", "") not in ("", "0")
    try:
        rv = cli.main(args=args, prog_name="geardyn", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.exceptions.Abort:
        _error("aborted")
        return 130
    except _NO_ARGS_IS_HELP as exc:  # bare ``geardyn`` (click >= 8.2): the help, success
        click.echo(exc.ctx.get_help() if exc.ctx is not None else cli.get_help(
            click.Context(cli, info_name="geardyn")))
        return 0
    except click.UsageError as exc:
        where = f" (see '{exc.ctx.command_path} --help')" if exc.ctx is not None else ""
        _error(exc.format_message() + where)
        return 2
    except click.ClickException as exc:  # FileError, BadParameter outside a context, ...
        _error(exc.format_message())
        return 2
    except KeyboardInterrupt:
        _error("interrupted")
        return 130
    except (ValueError, TypeError, tomllib.TOMLDecodeError, OSError) as exc:
        if debug:
            raise
        msg = str(exc) or type(exc).__name__
        if isinstance(exc, OSError) and exc.filename is not None and str(exc.filename) \
                not in msg:
            msg = f"{exc.filename}: {msg}"
        _error(msg)
        return 2
    except Exception as exc:  # a bug: still one line, the traceback on request
        if debug:
            raise
        _error(f"internal error ({type(exc).__name__}: {exc}); rerun with GEARDYN_DEBUG=1 for "
               f"the traceback")
        return 1
    return int(rv) if isinstance(rv, int) else 0


def main() -> None:
    """Console-script entry point: ``geardyn ...``."""
    sys.exit(run())


if __name__ == "__main__":
    main()
