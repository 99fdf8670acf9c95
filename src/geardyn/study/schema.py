"""The tables of a study file and their keys (``Key``: kind, default, rule), for the seed
gear pair's study (``SCHEMA``) and for a study on any model (``MODEL_SCHEMA``); the converters
are in ``geardyn.study.convert``, the validation in ``geardyn.study.resolve``."""

from __future__ import annotations

import math

from .convert import Key, _f, _i

#: the study's parts (table names), in the order they run
PART_TABLES = ("continuation", "figure1", "basins", "phi_comparison", "bifurcation_set",
               "seed_vs_geometry", "frf", "nvh")
#: the parts a seed study without ``[study] parts`` runs: these, and ``OPTIONAL_PARTS`` whose
#: table the file gives
DEFAULT_PARTS = PART_TABLES[:6]
#: parts that run only when listed in ``[study] parts`` or given as a table
OPTIONAL_PARTS = ("frf", "nvh")
META_TABLES = ("study", "model", "output")
#: the keys of the seed study's ``[model]`` (the ``GearModel`` fields but b and Omega)
GEAR_FIELDS = ("zeta", "Wm", "We", "chi", "beta_deg", "phi")
TABLES = META_TABLES + PART_TABLES

#: the parts of a study on any model (``[model] kind``), in the order they run
MODEL_PART_TABLES = ("diagram", "continuation", "lyapunov", "basins", "frf")
#: the parts a study on a model without ``[study] parts`` runs (and ``frf`` when given)
MODEL_DEFAULT_PARTS = MODEL_PART_TABLES[:4]

#: the seed study's parts that only the seed gear pair has, with the reason
SEED_ONLY = {
    "claims": "the claims table compares this run with the seed paper's numbers for its gear "
              "pair",
    "figure1": "the Figure-1 counterpart sweeps the seed gear pair's Omega at given backlashes b "
               "and feeds the seed's claims",
    "phi_comparison": "the phase comparison is about the seed's unstated forcing phase phi",
    "bifurcation_set": "the (Omega, b) bifurcation set and fault fingerprints are defined on the "
                       "gear pair's backlash b and its named parameters",
    "seed_vs_geometry": "the Table 2 comparison uses the seed's gear geometry",
    "nvh": "the NVH views (run-up waterfall in rpm, order cuts, DTE spectra, contact loss) use "
           "the seed's Table 2 gear geometry and its engineering units",
}



_RANGE = Key("range", [0.2, 2.0], "two numbers lo < hi with 0 < lo and hi <= 20",
             {"lo": 0.0, "hi": 20.0, "omega": True})
_GRID = Key("ipair", [5, 5], "two integers, each 1..50", {"lo": 1, "hi": 50})
_B_LIST = Key("floats", [0.2, 0.6], "a list of 1..8 distinct numbers, each 0 <= b <= 10",
              {"lo": 0.0, "hi": 10.0, "min_len": 1, "max_len": 8, "distinct": True})


def _diagram_keys(resolution, grid, transient, record, lle):
    return {
        "omega_range": _RANGE,
        "resolution": _i(resolution, "an integer, 2 <= resolution <= 20001", 2, 20001),
        "grid": Key("ipair", grid, "two integers, each 1..50", {"lo": 1, "hi": 50}),
        "transient": _i(transient, "an integer, 0 <= transient <= 100000", 0, 100000),
        "record": _i(record, "an integer, 2 <= record <= 10000", 2, 10000),
        "lle_periods": _i(lle, "an integer, 1 <= lle_periods <= 1000000", 1, 1000000),
        "max_period": _i(64, "an integer, 1 <= max_period <= record / 2", 1, 5000),
        "chunk": _i(64, "an integer, 1 <= chunk <= 100000", 1, 100000),
    }


def _hb_keys(observables=(), check_at=(), sweep_points: int = 21) -> dict:
    """The harmonic-balance keys of an ``[frf]`` table (``geardyn.hb.frc`` and its checks)."""
    return {
        "harmonics": _i(20, "an integer, 1 <= harmonics <= 200 (H: harmonics of Omega / period "
                        "in the Fourier series)", 1, 200),
        "period": _i(1, "an integer, 1 <= period <= 16 (a period-n orbit: harmonics of "
                     "Omega / n)", 1, 16),
        "observables": Key("names", list(observables), "a list of 1..8 state coordinate names "
                           "(empty: the first)", {"lengths": tuple(range(9))}),
        "max_error": _f(0.05, "a number, 0 < max_error <= 1 (the branch ends where the "
                        "truncation estimate exceeds max_error (1 + max |x|))", lo=0.0,
                        lo_open=True, hi=1.0),
        "max_step": _f(0.05, "a number, 0 < max_step <= 1 (largest arclength step)", lo=0.0,
                       lo_open=True, hi=1.0),
        "max_points": _i(2000, "an integer, 10 <= max_points <= 100000", 10, 100000),
        "checks": _i(5, "an integer, 0 <= checks <= 200 (branch points checked against exact "
                     "shooting, evenly spaced along the branch; used when check_at is empty)",
                     0, 200),
        "check_at": Key("numbers", list(check_at), "a list of 0..20 parameter values where "
                        "every crossing of the HB branch is checked against exact shooting "
                        "(empty: checks evenly spaced points)", {"min_len": 0, "max_len": 20}),
        "tolerance": _f(1e-3, "a number, 0 < tolerance <= 1 (a check agrees when the largest HB "
                        "state error over the period is at most tolerance x the branch's peak "
                        "amplitude)", lo=0.0, lo_open=True, hi=1.0),
        "exact": Key("bool", True, "true or false (also continue the exact shooting branch of "
                     "the range and overlay it)", {}),
        "sweep_points": _i(sweep_points, "an integer, 0 <= sweep_points <= 2001 (brute-force "
                           "up / down sweep values overlaid; 0: none)", 0, 2001),
        "sweep_transient": _i(200, "an integer, 0 <= sweep_transient <= 100000 (periods per "
                              "sweep value before the recorded one)", 0, 100000),
    }


def _pair_keys() -> dict:
    """The Table 2 pair's operating point (``geardyn.gears.OperatingPoint``)."""
    return {
        "torque_Nm": _f(17.0, "a number of N m, 0 < torque_Nm <= 10000", lo=0.0, lo_open=True,
                        hi=10000.0),
        "backlash_um": _f(8.0, "a number of um, 0 < backlash_um <= 1000", lo=0.0, lo_open=True,
                          hi=1000.0),
        "te_amplitude_um": _f(1.5, "a number of um, 0 <= te_amplitude_um <= 1000", lo=0.0,
                              hi=1000.0),
        "bc_um": _f(10.0, "a number of um, 0 < bc_um <= 1000", lo=0.0, lo_open=True, hi=1000.0),
        "zeta": _f(0.04, "a number, 0 < zeta <= 1", lo=0.0, lo_open=True, hi=1.0),
    }


def _rpm_range(default) -> Key:
    return Key("range", default, "two numbers lo < hi with 0 < lo and hi <= 100000 (pinion "
               "speeds in rpm)", {"lo": 0.0, "hi": 100000.0})


#: ``[frf]`` of the seed study (the gear pair at backlash b) and ``[nvh]`` (the Table 2 pair)
HB_TABLES: dict[str, dict[str, Key]] = {
    "frf": {
        "enabled": Key("bool", True, "true or false", {}),
        "b": _f(0.6, "a number, 0 <= b <= 10", lo=0.0, hi=10.0),
        "omega_range": Key("range", [0.5, 0.8], _RANGE.rule, _RANGE.args),
        **_hb_keys(["y1"], [0.56, 0.61, 0.65], 31),  # interval A, checked at its basin values
    },
    "nvh": {
        "enabled": Key("bool", True, "true or false", {}),
        **_pair_keys(),
        "observable": Key("choice", "dte", "one of dte (dynamic transmission error, um), force "
                          "(dynamic mesh force, N)", {"choices": ("dte", "force")}),
        "runup_rpm": _rpm_range([7800.0, 10000.0]),
        "rpm_per_s": _f(20000.0, "a number of rpm/s, 0 < rpm_per_s <= 1e7 (the run-up's rate)",
                        lo=0.0, lo_open=True, hi=1e7),
        "window": _f(0.01, "a number of s, 0 < window <= 10 (short-time spectra; frequency "
                     "resolution 1 / window), at most the run-up's duration", lo=0.0,
                     lo_open=True, hi=10.0),
        "overlap": _f(0.5, "a number, 0 <= overlap < 1", lo=0.0, hi=1.0, hi_open=True),
        "orders": _i(5, "an integer, 1 <= orders <= 50 (mesh orders 1..orders drawn and cut)",
                     1, 50),
        "samples": _i(32, "an integer, 8 <= samples <= 1024 (exact samples per mesh period of "
                      "the run-up)", 8, 1024),
        "block": _i(16, "an integer, 1 <= block <= 100000 (mesh periods per order-tracking "
                    "block)", 1, 100000),
        "spectrum_rpm": Key("floats", [9000.0, 12000.0], "a list of 1..8 distinct speeds in "
                            "rpm, each 0 < rpm <= 100000 (one DTE spectrum per speed)",
                            {"lo": 0.0, "lo_open": True, "hi": 100000.0, "min_len": 1,
                             "max_len": 8, "distinct": True}),
        "spectrum_periods": _i(32, "an integer, 1 <= spectrum_periods <= 100000", 1, 100000),
        "spectrum_samples": _i(128, "an integer, 8 <= spectrum_samples <= 8192", 8, 8192),
        "max_order": _f(10.0, "a number, 0 < max_order <= 1000 (largest order drawn and listed)",
                        lo=0.0, lo_open=True, hi=1000.0),
        "transient": _i(300, "an integer, 0 <= transient <= 10000000 (mesh periods discarded "
                        "per steady speed)", 0, 10000000),
        "contact_rpm": _rpm_range([4000.0, 19000.0]),
        "contact_points": _i(31, "an integer, 2 <= contact_points <= 2001", 2, 2001),
        "contact_periods": _i(32, "an integer, 1 <= contact_periods <= 100000", 1, 100000),
        "sweep": Key("bool", True, "true or false (each speed starts from the previous end "
                     "state; false: from rest)", {}),
    },
}


SCHEMA: dict[str, dict[str, Key]] = {
    "study": {
        "name": Key("str", "study", "1..80 letters, digits, spaces, '.', '_' or '-', not "
                    "starting with '.' (it names the default run directory)", {}),
        "description": Key("str0", "", "a string", {}),
        "profile": Key("str0", "", "a string", {}),
        "parts": Key("choices", list(DEFAULT_PARTS),
                     "a list of part names, each one of " + ", ".join(PART_TABLES),
                     {"choices": PART_TABLES, "allow_empty": True}),
    },
    "model": {
        "zeta": _f(0.04, "a number >= 0", lo=0.0),
        "Wm": _f(0.15, "a finite number"),
        "We": _f(0.15, "a finite number"),
        "chi": _f(0.1, "a number, 0 <= chi < 1", lo=0.0, hi=1.0, hi_open=True),
        "beta_deg": _f(21.0, "a number of degrees, 0 <= beta_deg < 90", lo=0.0, hi=90.0,
                       hi_open=True),
        "phi": Key("angle", math.pi, "a number or a multiple of pi such as \"pi\"", {}),
    },
    "figure1": {
        "enabled": Key("bool", True, "true or false", {}),
        "b": _B_LIST,
        **_diagram_keys(1801, [5, 5], 500, 128, 1000),
    },
    "continuation": {
        "enabled": Key("bool", True, "true or false", {}),
        "b": Key("floats", [0.6, 0.2], _B_LIST.rule, _B_LIST.args),
        "omega_range": _RANGE,
        "max_period": _i(8, "an integer, 1 <= max_period <= 64", 1, 64),
        "max_points": _i(20000, "an integer, 10 <= max_points <= 1000000", 10, 1000000),
        "step": _f(0.01, "a number, 0 < step <= 0.5", lo=0.0, lo_open=True, hi=0.5),
        "max_step": _f(0.05, "a number, 0 < max_step <= 0.5", lo=0.0, lo_open=True, hi=0.5),
    },
    "basins": {
        "enabled": Key("bool", True, "true or false", {}),
        "b": _f(0.6, "a number, 0 <= b <= 10", lo=0.0, hi=10.0),
        "intervals": Key("intervals", {"A": [0.56, 0.61, 0.65], "B": [1.2, 1.22, 1.24]},
                         "a table of interval name -> list of 1..20 increasing Omega values, "
                         "each 0 < Omega <= 20", {}),
        "resolution": Key("ipair", [400, 400], "two integers, each 4..4000",
                          {"lo": 4, "hi": 4000}),
        "window": Key("window", [[-1.5, 2.5], [-2.0, 2.0]],
                      "[[y1_min, y1_max], [y2_min, y2_max]] with min < max, finite", {}),
        "method": Key("choice", "scm", "one of scm, recurrence",
                      {"choices": ("scm", "recurrence")}),
        "cross_check_resolution": Key("ipair", [200, 200], "two integers, each 4..2000",
                                      {"lo": 4, "hi": 2000}),
        "uncertainty_samples": _i(1500, "an integer, 10 <= uncertainty_samples <= 1000000",
                                  10, 1000000),
        "manifolds": Key("bool", True, "true or false", {}),
    },
    "phi_comparison": {
        "enabled": Key("bool", True, "true or false", {}),
        "b": _f(0.6, "a number, 0 <= b <= 10", lo=0.0, hi=10.0),
        "phi": Key("angle", 0.0, "a number or a multiple of pi such as \"pi/2\"", {}),
        **_diagram_keys(901, [5, 5], 500, 128, 1000),
    },
    "bifurcation_set": {
        "enabled": Key("bool", True, "true or false", {}),
        "omega_range": _RANGE,
        "b_range": Key("range", [0.05, 1.0], "two numbers lo < hi with 0 < lo and hi <= 10",
                       {"lo": 0.0, "hi": 10.0}),
        "seeds": Key("floats", [0.2, 0.6, 0.95], "a list of 1..8 distinct numbers, each "
                     "0 <= b <= 10, inside b_range",
                     {"lo": 0.0, "hi": 10.0, "min_len": 1, "max_len": 8, "distinct": True}),
        "sensitivity_b": _f(0.6, "a number, 0 <= b <= 10", lo=0.0, hi=10.0),
        "curve_periods": _i(2, "an integer, 1 <= curve_periods <= 2 (1: curves of the "
                            "period-1 orbits; 2: of the period-1 and period-2 orbits)", 1, 2),
        "plane_points": Key("ipair", [73, 20], "two integers, each 2..400 (Omega x b values of "
                            "the brute-force parameter plane under the curves)",
                            {"lo": 2, "hi": 400}),
        "bc_um": _f(10.0, "a number of um, 0 < bc_um <= 1000 (length scale of the Table 2 "
                    "pair's physical-units figure)", lo=0.0, lo_open=True, hi=1000.0),
    },
    "seed_vs_geometry": {
        "enabled": Key("bool", True, "true or false", {}),
        **_pair_keys(),
        "rpm_range": _rpm_range([4000.0, 14000.0]),
        "rpm_points": _i(101, "an integer, 2 <= rpm_points <= 2001", 2, 2001),
        "grade": _i(5, "an integer ISO 1328-1 accuracy grade, 0 <= grade <= 12", 0, 12),
        "order": _i(5, "an integer, 1 <= order <= 20 (harmonics of stiffness and TE)", 1, 20),
        "grid": Key("ipair", [3, 3], "two integers, each 1..50", {"lo": 1, "hi": 50}),
        "transient": _i(200, "an integer, 0 <= transient <= 100000", 0, 100000),
        "record": _i(32, "an integer, 2 <= record <= 10000", 2, 10000),
        "lle_periods": _i(100, "an integer, 1 <= lle_periods <= 1000000", 1, 1000000),
        "max_period": _i(16, "an integer, 1 <= max_period <= record / 2", 1, 5000),
        "max_shift_rpm": _f(1000.0, "a number of rpm, 0 < max_shift_rpm <= 100000 (farthest "
                            "seed and geometric events paired as one event that moved)",
                            lo=0.0, lo_open=True, hi=100000.0),
    },
    **HB_TABLES,
    "output": {
        "formats": Key("choices", ["png", "svg", "pdf"],
                       "a list of figure formats from png, svg, pdf that contains png (the "
                       "report embeds PNG)", {"choices": ("png", "svg", "pdf"),
                                              "require": "png"}),
    },
}

#: keys people put in the wrong table, with where they belong
_HINTS = {
    ("model", "b"): "b is set by each part: [figure1] b, [continuation] b, [basins] b, "
                    "[phi_comparison] b",
    ("model", "Omega"): "Omega is swept by the parts: use omega_range (figure1, continuation, "
                        "phi_comparison) or [basins] intervals",
    ("model", "omega"): "Omega is swept by the parts: use omega_range (figure1, continuation, "
                        "phi_comparison) or [basins] intervals",
}



# -- studies on any model ([model] kind) ----------------------------------------------------------
def _state_key(what: str) -> Key:
    return Key("numbers", [], f"a list of d numbers, one per state coordinate ({what}; empty: "
               f"the origin)", {"min_len": 0, "max_len": 64})


_PARAM = Key("str0", "Omega", "the name of a parameter of the model", {})
_SPAN = Key("span", [0.2, 2.0], "two finite numbers lo < hi", {})
_VALUES = Key("numbers", [], "a list of 0..20 values of param (empty: the model's own value)",
              {"min_len": 0, "max_len": 20})
_AXES = Key("names", [], "two different state coordinate names (empty: the first two)", {})
_ON = Key("bool", True, "true or false", {})

MODEL_SCHEMA: dict[str, dict[str, Key]] = {
    "study": {**{k: SCHEMA["study"][k] for k in ("name", "description", "profile")},
              "parts": Key("choices", list(MODEL_DEFAULT_PARTS),
                           "a list of part names, each one of " + ", ".join(MODEL_PART_TABLES),
                           {"choices": MODEL_PART_TABLES, "allow_empty": True})},
    "diagram": {
        "enabled": _ON, "param": _PARAM, "range": _SPAN,
        "resolution": _i(101, "an integer, 2 <= resolution <= 20001", 2, 20001),
        "observable": Key("str0", "", "a state coordinate name of the model (empty: the "
                          "first)", {}),
        "grid": Key("ipair", [3, 3], "two integers, each 1..50 (initial conditions per value "
                    "on the slice axes x window)", {"lo": 1, "hi": 50}),
        "window": Key("window", [[-1.0, 1.0], [-1.0, 1.0]],
                      "[[a_min, a_max], [b_min, b_max]] with min < max, finite", {}),
        "axes": _AXES, "fixed": _state_key("the coordinates off the slice axes"),
        "sweeps": Key("choices", ["up", "down"], "a list from up, down",
                      {"choices": ("up", "down"), "allow_empty": True}),
        "sweep_start": _state_key("the sweeps' first state"),
        "transient": _i(300, "an integer, 0 <= transient <= 100000", 0, 100000),
        "record": _i(64, "an integer, 2 <= record <= 10000", 2, 10000),
        "lle_periods": _i(200, "an integer, 0 <= lle_periods <= 1000000", 0, 1000000),
        "max_period": _i(32, "an integer, 1 <= max_period <= record / 2", 1, 5000),
    },
    "continuation": {
        "enabled": _ON, "param": _PARAM, "range": _SPAN,
        "start": _state_key("the guess of the orbit at the first value of range"),
        "period": _i(1, "an integer, 1 <= period <= 64", 1, 64),
        "max_points": _i(5000, "an integer, 10 <= max_points <= 1000000", 10, 1000000),
        "step": _f(0.01, "a number, 0 < step <= 0.5", lo=0.0, lo_open=True, hi=0.5),
        "max_step": _f(0.05, "a number, 0 < max_step <= 0.5", lo=0.0, lo_open=True, hi=0.5),
    },
    "lyapunov": {
        "enabled": _ON, "param": _PARAM, "values": _VALUES, "y0": _state_key("the start"),
        "periods": _i(2000, "an integer, 1 <= periods <= 10000000", 1, 10000000),
        "transient": _i(500, "an integer, 0 <= transient <= 10000000", 0, 10000000),
    },
    "basins": {
        "enabled": _ON, "param": _PARAM, "values": _VALUES, "axes": _AXES,
        "window": Key("window", [[-2.0, 2.0], [-2.0, 2.0]],
                      "[[a_min, a_max], [b_min, b_max]] with min < max, finite", {}),
        "fixed": _state_key("the coordinates off the slice axes"),
        "resolution": Key("ipair", [40, 40], "two integers, each 4..2000", {"lo": 4, "hi": 2000}),
        "transient": _i(200, "an integer, 0 <= transient <= 100000", 0, 100000),
        "record": _i(32, "an integer, 4 <= record <= 10000", 4, 10000),
        "max_periods": _i(2000, "an integer, 1 <= max_periods <= 1000000", 1, 1000000),
        "max_period": _i(16, "an integer, 1 <= max_period <= record / 2", 1, 5000),
        "tol": _f(1e-7, "a number, 0 < tol <= 0.1", lo=0.0, lo_open=True, hi=0.1),
    },
    "frf": {"enabled": _ON, "param": _PARAM, "range": _SPAN, **_hb_keys()},
    "output": SCHEMA["output"],
}
MODEL_TABLES = ("study", "model", "output") + MODEL_PART_TABLES
