"""Shared pieces of the subcommands: model flags, value types, output directories, printing."""

from __future__ import annotations

import functools
import json
import math
import sys
import uuid
from pathlib import Path

import click

from ..study.spec import parse_number

#: flag -> GearModel field, help: the gear pair's own flags (``--omega`` sets every model's
#: Omega; another model's parameters are set by name with ``--set NAME=VALUE``)
MODEL_FLAGS = (
    ("zeta", "zeta", "gear pair only: damping ratio (>= 0) [default 0.04]"),
    ("wm", "Wm", "gear pair only: dimensionless mean load Wm [default 0.15]"),
    ("we", "We", "gear pair only: dimensionless transmission-error amplitude We "
                 "[default 0.15]"),
    ("chi", "chi", "gear pair only: mesh-stiffness fluctuation, 0 <= chi < 1 [default 0.1]"),
    ("beta", "beta_deg", "gear pair only: helix angle in degrees, 0 <= beta < 90 [default 21]"),
    ("b", "b", "gear pair only: half backlash (>= 0) [default 0.6]"),
    ("omega", "Omega", "excitation frequency ratio Omega (> 0), of any model [default 1.2 for "
                       "the gear pair, the model's own otherwise]"),
    ("phi", "phi", "gear pair only: phase of the error forcing: a number or pi, pi/2, -pi/4, "
                   "3pi/2 ... [default pi, the seed-study preset; 0 is the model as written]"),
)

MODEL_HELP = ("Model flags default to the seed study's Table 1 with the phi = pi preset "
              "(GearModel.seed_study()); numbers accept pi expressions (pi, pi/2, 3pi/4).")

#: the command line's start values of the gear pair (the seed study's interval-A backlash)
GEAR_DEFAULTS = {"b": 0.6, "Omega": 1.2}


class Number(click.ParamType):
    """A finite number; ``pi`` expressions allowed."""

    name = "number"

    def convert(self, value, param, ctx):
        if isinstance(value, float):
            return value
        try:
            return parse_number(value, "the value")
        except ValueError as exc:
            self.fail(str(exc), param, ctx)


class Numbers(click.ParamType):
    """``count`` comma-separated numbers (``0.8,0`` or ``0.8 0``)."""

    def __init__(self, count: int, what: str):
        self.count, self.what = count, what
        self.name = what

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        parts = [p for p in str(value).replace(",", " ").split() if p]
        if len(parts) != self.count:
            self.fail(f"expected {self.count} comma-separated numbers ({self.what}), got "
                      f"{value!r}", param, ctx)
        try:
            return tuple(parse_number(p, "each number") for p in parts)
        except ValueError as exc:
            self.fail(str(exc), param, ctx)


class Cells(click.ParamType):
    """A grid size: ``100`` (square) or ``100x80``."""

    name = "N[xM]"

    def __init__(self, lo: int = 1, hi: int = 100000):
        self.lo, self.hi = lo, hi

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        s = str(value).lower().replace("*", "x").replace(",", "x")
        try:
            parts = tuple(int(p) for p in s.split("x"))
        except ValueError:
            self.fail(f"expected N or NxM with integers, got {value!r}", param, ctx)
        if len(parts) == 1:
            parts = parts * 2
        if len(parts) != 2 or not all(self.lo <= p <= self.hi for p in parts):
            self.fail(f"expected N or NxM with integers {self.lo}..{self.hi}, got {value!r}",
                      param, ctx)
        return parts


class FiniteRange(click.FloatRange):
    """A float in a range that is also finite (click's FloatRange lets ``nan`` through)."""

    def convert(self, value, param, ctx):
        v = super().convert(value, param, ctx)
        if not math.isfinite(v):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return v


class Limit(click.ParamType):
    """A resource limit for ``geardyn.limits``: a size (``2G``) or a count of grid steps."""

    def __init__(self, kind: str):
        self.kind = kind
        self.name = "SIZE" if kind == "max_memory" else "STEPS"

    def convert(self, value, param, ctx):
        from .. import limits

        try:
            if self.kind == "max_memory":
                return limits.parse_size(value, "the value")
            return limits.parse_work(value, "the value")
        except (TypeError, ValueError) as exc:
            self.fail(str(exc), param, ctx)


NUMBER = Number()
PAIR = Numbers(2, "y1,y2")


def limit_options(f):
    """Add ``--max-memory`` / ``--max-work`` (``geardyn.limits``) to a command: set for its run
    and exported to the environment (``GEARDYN_MAX_MEMORY`` / ``GEARDYN_MAX_WORK``) so that
    worker processes see them too; both are restored afterwards."""

    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        import os

        from .. import limits

        mem, work = kwargs.pop("max_memory"), kwargs.pop("max_work")
        saved = {k: os.environ.get(k) for k in (limits.ENV_MEMORY, limits.ENV_WORK)}
        try:
            for env, v in ((limits.ENV_MEMORY, mem), (limits.ENV_WORK, work)):
                if v is not None:
                    os.environ[env] = repr(v) if isinstance(v, float) else str(v)
            with limits.override(max_memory=mem, max_work=work):
                return f(*args, **kwargs)
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v

    wrapper = click.option(
        "--max-work", type=Limit("max_work"), default=None,
        help="limit on the grid steps integrated (trajectories x periods x steps per period), "
             "e.g. 1e12 or inf [default 1e11, or GEARDYN_MAX_WORK]")(wrapper)
    wrapper = click.option(
        "--max-memory", type=Limit("max_memory"), default=None,
        help="limit on the memory of one allocation, e.g. 8G or inf [default 2G, or "
             "GEARDYN_MAX_MEMORY]")(wrapper)
    return wrapper


def model_options(f):
    """Add the model flags; the command receives ``model`` (a validated GearModel)."""

    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        from ..models.gear import GearModel

        changes = {}
        for flag, fld, _ in MODEL_FLAGS:
            v = kwargs.pop(flag)
            if v is not None:
                changes[fld] = v
        try:
            kwargs["model"] = preset_model(GearModel, **{**GEAR_DEFAULTS, **changes})
        except (ValueError, TypeError) as exc:
            raise click.UsageError(f"invalid model: {exc}") from None
        return f(*args, **kwargs)

    return limit_options(gear_flag_options(wrapper))


def gear_flag_options(f):
    """The gear-pair flags (``MODEL_FLAGS``) as click options of ``f``."""
    for flag, _fld, helptext in reversed(MODEL_FLAGS):
        f = click.option(f"--{flag}", type=NUMBER, default=None, help=helptext)(f)
    return f


def json_option(f):
    return click.option("--json", "as_json", is_flag=True,
                        help="print machine-readable JSON on stdout instead of text")(f)


class OutDir(click.Path):
    """An output directory; the empty string is refused (it would silently mean the working
    directory)."""

    def convert(self, value, param, ctx):
        if isinstance(value, str) and not value.strip():
            self.fail("empty path: name a directory (. for the working directory)", param, ctx)
        return super().convert(value, param, ctx)


def out_option(required: bool = False, help_text: str = "directory for the results"):
    return click.option("--out", "out", type=OutDir(file_okay=False, path_type=Path),
                        required=required, default=None, help=help_text)


def ensure_out(path: Path | None, lock: bool = True) -> Path | None:
    """Create ``path`` and check it is writable (one-line error otherwise).  With ``lock``, hold
    the directory's exclusive lock (``geardyn.storage.directory_lock``, as study runs do) until
    the command ends: a second process writing into the same directory fails cleanly."""
    if path is None:
        return None
    path = Path(path)
    try:
        if path.exists() and not path.is_dir():
            raise click.UsageError(f"--out {path}: exists and is not a directory")
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".geardyn-write-test-{uuid.uuid4().hex}"
        probe.write_bytes(b"")
        probe.unlink()
    except click.UsageError:
        raise
    except OSError as exc:
        raise click.UsageError(f"--out {path}: cannot write there: "
                               f"{exc.strerror or exc}") from None
    ctx = click.get_current_context(silent=True)
    if lock and ctx is not None:
        from ..storage import directory_lock

        ctx.with_resource(directory_lock(
            path, f"--out {path}: another geardyn process is writing into this directory (it "
                  f"holds the lock {path / '.geardyn.lock'}); wait for it or choose another "
                  f"--out"))
    return path


def default_state(model) -> tuple:
    """The usual start state: the model's static equilibrium (``GearModel``'s formula, or the
    generic ``PiecewiseLinearModel.static_equilibrium``); the origin, with a note on stderr,
    for a model that has none (e.g. a free flight between impact stops)."""
    try:
        return tuple(float(v) for v in model.static_equilibrium)
    except ValueError as exc:
        note(f"note: no static equilibrium to start from ({exc}); starting from the origin")
        return (0.0,) * model.dimension


def model_dict(model) -> dict:
    """The model's class name (``model``) and every field by name, the gear pair's included."""
    import dataclasses

    return {"model": type(model).__name__, **dataclasses.asdict(model)}


def gear_engine(model) -> bool:
    """Whether ``model`` runs on the gear pair's own engines (its unrolled map, the grid engine
    of ``bifurcation_diagram`` / ``parameter_plane``, ``geardyn.lyapunov``, ``strobe``), which
    the analyses choose by class and whose options (the default box of ``--grid``, ``--chunk``)
    only it takes: the one place the command line asks."""
    from ..models.gear import GearModel

    return isinstance(model, GearModel)


def preset_model(cls, **changes):
    """The model the command line builds when it names ``cls``: the class's default named
    preset with ``changes`` over it (``cls.preset()``, the presets the models offer; the gear
    pair's is ``"seed_study"``, phi = pi), or its defaults where it offers none."""
    return cls.preset(None, **changes)


#: the one status vocabulary of every command's JSON (``status``, with the kernel's integer
#: ``status_code`` beside it), the gear pair's flow and the generic flow alike; a shot orbit
#: whose map worked but whose Newton did not converge is ``not_converged``
STATUS_NAMES = {0: "ok", 1: "diverged", 2: "event_overflow", 3: "forbidden_region"}


def status_fields(code, converged: bool = True) -> dict:
    """``{"status": name, "status_code": code}`` (``STATUS_NAMES``; ``not_converged`` when the
    map worked but Newton did not converge)."""
    code = int(code)
    name = "not_converged" if code == 0 and not converged else STATUS_NAMES.get(
        code, f"failed_{code}")
    return {"status": name, "status_code": code}


def model_line(model) -> str:
    """One line naming the model and its parameter values."""
    return f"{type(model).__name__}(" + ", ".join(
        f"{k} = {getattr(model, k):g}" for k in model.parameters) + ")"


def coordinate_levels(model) -> dict:
    """``{k: [c, ...]}``: the switching surfaces of ``model`` that lie on one state coordinate,
    ``x[k] = c`` (drawn as lines in its figures)."""
    levels: dict = {}
    for sf in model.surfaces():
        n = [float(v) for v in sf.normal]
        nz = [k for k, v in enumerate(n) if v != 0.0]
        if len(nz) == 1:
            levels.setdefault(nz[0], []).append(float(sf.offset) / n[nz[0]])
    return levels


def contact_phases_line(data: dict) -> str:
    """The line of a trajectory's or orbit's contact phases (``data``: its JSON, keys
    ``sticking``, ``sliding``, ``chatter_cut``), empty when it has none.  ``chatter_cut`` keeps
    its old key name but counts the chatter sequences accumulated: each impact sequence on a
    stop resolved up to its accumulation point (``FlowStats.chatter_cut``), then sticking."""
    parts = [f"{data[k]} {what}" for k, what in (
        ("sticking", "sticking phases"), ("sliding", "sliding phases"),
        ("chatter_cut", "chatter sequences accumulated (resolved to their accumulation point)"))
        if data.get(k)]
    return "  " + ", ".join(parts) if parts else ""


def _jsonable(x):
    import numpy as np

    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, complex | np.complexfloating):
        return {"re": float(x.real), "im": float(x.imag)}
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, Path):
        return str(x)
    return x


def emit(as_json: bool, data: dict, text: str) -> None:
    """Print ``data`` as JSON or ``text``."""
    if as_json:
        click.echo(json.dumps(_jsonable(data), indent=1, sort_keys=True))
    else:
        click.echo(text)


def note(text: str) -> None:
    """A progress/info line on stderr (keeps stdout clean for --json)."""
    print(text, file=sys.stderr, flush=True)


def save_fig(fig, stem: Path, formats=("png", "svg")) -> list[str]:
    from ..plots.diagram import save_figure

    return [str(p) for p in save_figure(fig, stem, formats=formats, dpi=200)]


def fmt_mults(mults) -> str:
    out = []
    for z in mults:
        z = complex(z)
        out.append(f"{z.real:+.6f}" if abs(z.imag) < 1e-12 else
                   f"{z.real:+.6f}{z.imag:+.6f}j (|{abs(z):.6f}|)")
    return ", ".join(out)


# -- any model: --model NAME --set k=v ----------------------------------------------------------
def parse_settings(items) -> dict:
    """``("gap=0.63,stop_stiffness=20", "harmonics=[[1, 1.0, 0.0]]")`` -> a dict; values are
    numbers (pi expressions allowed) or JSON lists/booleans; commas inside brackets belong to
    the value."""
    import json

    out = {}
    for item in items:
        parts, depth, cur = [], 0, ""
        for ch in item:
            depth += ch in "[("
            depth -= ch in "])"
            if ch == "," and depth == 0:
                parts.append(cur)
                cur = ""
            else:
                cur += ch
        parts.append(cur)
        for part in filter(None, (p.strip() for p in parts)):
            key, eq, raw = part.partition("=")
            if not eq or not key.strip():
                raise click.UsageError(f"--set expects name=value, got {part!r}")
            raw = raw.strip()
            try:
                value = NUMBER.convert(raw, None, None)
            except click.BadParameter:
                try:
                    value = json.loads(raw.replace("(", "[").replace(")", "]"))
                except ValueError:
                    raise click.UsageError(f"--set {key.strip()}: {raw!r} is neither a number "
                                           "nor a JSON list/boolean") from None
            out[key.strip()] = value
    return out


def build_any_model(name, gear_flags: dict, settings: dict):
    """The model of ``--model name`` (default: the gear pair, seed-study preset) from the gear
    flags given (``Omega`` applies to every model) and the ``--set`` settings."""
    import dataclasses

    from ..models import model_class
    from ..models.gear import GearModel

    try:
        cls = model_class(name or "gear_pair")
    except (ValueError, TypeError) as exc:
        raise click.UsageError(str(exc)) from None
    if dataclasses.is_dataclass(cls):
        known = [f.name for f in dataclasses.fields(cls)]
        for key, value in settings.items():
            if key not in known:
                raise click.UsageError(f"--set {key}={value}: {key!r} is not a parameter of "
                                       f"{cls.__name__}; parameters are {', '.join(known)}")
    own = [flag for flag, fld, _ in MODEL_FLAGS if fld in gear_flags and fld != "Omega"]
    if own and cls is not GearModel:
        raise click.UsageError(f"--{own[0]} is a gear-pair flag; set the parameters of "
                               f"--model {name} with --set NAME=VALUE (geardyn models {name} "
                               f"lists them)")
    start = GEAR_DEFAULTS if cls is GearModel else {}
    try:
        return preset_model(cls, **{**start, **gear_flags, **settings})
    except (ValueError, TypeError) as exc:
        raise click.UsageError(f"invalid model: {exc}") from None


def any_model_options(f):
    """The gear flags plus ``--model NAME`` (a shipped model or ``package.module:Class``) and
    ``--set name=value,...`` for its parameters; the command receives ``model`` (any
    ``PiecewiseLinearModel``)."""

    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        name = kwargs.pop("model_name")
        settings = parse_settings(kwargs.pop("settings"))
        gear = {fld: kwargs.pop(flag) for flag, fld, _ in MODEL_FLAGS}
        kwargs["model"] = build_any_model(name, {k: v for k, v in gear.items() if v is not None},
                                          settings)
        return f(*args, **kwargs)

    wrapper = gear_flag_options(wrapper)
    wrapper = click.option("--set", "settings", multiple=True, metavar="NAME=VALUE,...",
                           help="parameters of the model by name, any model's (repeatable; "
                                "'geardyn models NAME' lists them), e.g. "
                                "gap=0.63,stop_stiffness=20 or, for the gear pair, "
                                "b=0.6,zeta=0.05")(wrapper)
    wrapper = click.option("--model", "model_name", default=None, metavar="NAME",
                           help="gear_pair (default), multi_harmonic_gear, one_sided_stop, "
                                "impact_pair, two_clearance, lateral_torsional, "
                                "axial_lateral_torsional, coulomb_oscillator, "
                                "clutch_drivetrain, or a user's "
                                "'package.module:ClassName'")(wrapper)
    return limit_options(wrapper)


def y0_option(f):
    """``--y0 X1,X2,...``: the initial state of one trajectory (read by ``start_state``)."""
    return click.option("--y0", default=None, metavar="X1,X2,...",
                        help="initial state [default: the model's static equilibrium; the "
                             "origin for a model without one]")(f)


def transient_option(default: int):
    """``--transient N``: the periods of one trajectory discarded first (0 .. 10_000_000)."""
    return click.option("--transient", type=click.IntRange(0, 10_000_000), default=default,
                        show_default=True, help="periods discarded first")


def start_state(model, guess, option: str = "--guess"):
    """The ``--guess`` / ``--y0`` state (``option``: the model's dimension, comma-separated
    numbers) or the default start state (``default_state``: the static equilibrium, or the
    origin for a model without one)."""
    if guess is None:
        return default_state(model)
    try:
        return Numbers(model.dimension, ",".join(model.state_names)).convert(guess, None, None)
    except click.BadParameter as exc:
        raise click.UsageError(f"Invalid value for '{option}': {exc.message}") from None
