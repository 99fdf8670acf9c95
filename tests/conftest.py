import math

import numpy as np
import pytest

from geardyn import GearModel

#: The long end-to-end tests (subprocesses, killed and resumed runs, whole studies, the CLI
#: writing figures, the browser): marked ``slow`` here, in one place, so that
#: ``pytest -m "not slow"`` (``make test-fast``) skips them and ``make test`` still runs them.
#: Chosen from ``pytest --durations=30`` of the full suite (each took 1.5 s or more).  A test
#: module named without ``::`` is slow as a whole; tests/test_suite_marks.py checks that every
#: entry names an existing test.
SLOW_TESTS = (
    "tests/test_golden.py::test_quick_study_claims_equal_the_golden_file",
    "tests/test_study_resume.py::test_sigkill_at_several_points_then_resume",
    "tests/test_basins.py::test_single_attractor_fills_the_window",
    "tests/test_report_browser.py",
    "tests/test_cli_commands.py::test_diagram_writes_a_resumable_dataset",
    "tests/test_design_cli.py::test_design_writes_maps_report_and_prints_zones",
    "tests/test_cli_json.py::test_design",
    "tests/test_scaleout.py::test_worker_killed_mid_sweep_completes_identically",
    "tests/test_scaleout.py::test_interrupted_sweep_resumes",
    "tests/test_readme.py::test_readme_example_runs",
    "tests/test_diagram.py::test_figure_files",
    "tests/test_cli_errors.py::test_real_entry_point_one_line",
    "tests/test_lateral_torsional.py::test_continuation_finds_a_bearing_grazing",
    "tests/test_diagram_resume.py::test_killed_subprocess_resumes_bit_identical",
    "tests/test_curves.py::test_curves_lie_on_the_region_boundaries_of_the_brute_force_plane",
    "tests/test_curves.py::test_bifurcation_set_figure_in_physical_units_over_the_plane",
    "tests/test_curves.py::test_bifurcation_set_numbers_curves_by_rule_and_lists_each_codim2_"
    "point_once",
    "tests/test_curves.py::test_period2_pd_grazing_point_matches_an_independent_solution",
)


def is_slow(nodeid: str) -> bool:
    """Whether the test ``nodeid`` is one of ``SLOW_TESTS`` (parameters ignored)."""
    base = nodeid.split("[", 1)[0]
    return any(base == s or (("::" not in s) and base.startswith(s + "::")) for s in SLOW_TESTS)


def pytest_collection_modifyitems(config, items):
    for item in items:
        if is_slow(item.nodeid):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def interval_a():
    """The seed's interval A point (b = 0.6, Omega = 0.61, phi = pi preset)."""
    return GearModel.seed_study(Omega=0.61)


def linear_contact_orbit(model: GearModel):
    """Closed-form periodic orbit of the chi = 0 system in permanent contact.

    y = b + Wm / cb + Re[We Omega^2 exp(i(Omega tau + phi)) / (cb - Omega^2 + 2 i zeta cb Omega)]
    """
    cb = model.cos_beta
    om = model.Omega
    amp = model.We * om**2 / (cb - om**2 + 2j * model.zeta * cb * om)
    z0 = amp * np.exp(1j * model.phi)
    y1 = model.b + model.Wm / cb + z0.real
    y2 = (1j * om * z0).real
    return np.array([y1, y2]), abs(amp)


def linear_contact_multipliers(model: GearModel):
    from scipy.linalg import expm

    cb = model.cos_beta
    a = np.array([[0.0, 1.0], [-cb, -2 * model.zeta * cb]])
    return np.linalg.eigvals(expm(a * model.period))


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


__all__ = ["linear_contact_orbit", "linear_contact_multipliers", "math"]
