import numpy as np

from geardyn.floquet import escape_type, flip_test, fold_test, is_stable, multipliers, ns_test


def test_multipliers_sorted_by_modulus():
    lam = multipliers(np.diag([0.1, -2.0]))
    np.testing.assert_allclose(lam, [-2.0, 0.1])
    assert lam.dtype.kind == "c"


def test_test_functions_vanish_at_their_bifurcations():
    assert fold_test(np.diag([1.0, 0.3])) == 0.0
    assert flip_test(np.diag([-1.0, 0.3])) == 0.0
    rot = lambda r, t: r * np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])  # noqa
    assert abs(ns_test(rot(1.0, 0.7))) < 1e-14
    assert ns_test(rot(0.9, 0.7)) < 0 < ns_test(rot(1.1, 0.7))
    assert np.sign(fold_test(np.diag([0.9, 0.3]))) != np.sign(fold_test(np.diag([1.1, 0.3])))
    assert np.sign(flip_test(np.diag([-0.9, 0.3]))) != np.sign(flip_test(np.diag([-1.1, 0.3])))


def test_escape_type_and_stability():
    assert escape_type([0.5, 0.2]) is None and is_stable([0.5, 0.2])
    assert escape_type([1.5, 0.2]) == "+1"
    assert escape_type([-1.5, 0.2]) == "-1"
    assert escape_type([1.1 + 0.5j, 1.1 - 0.5j]) == "complex"
    assert not is_stable([1.0, 0.1])
