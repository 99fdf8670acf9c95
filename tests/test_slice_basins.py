"""Basins of any model on a 2-D slice (``geardyn.basins.slice_basins``): each cell's label is the
fate of its own trajectory."""

import numpy as np
import pytest

import geardyn
from geardyn.basins import UNRESOLVED
from geardyn.basins.slice import slice_basins
from geardyn.models import TwoClearance
from support.cli import check_usage_error

WINDOW = ((-1.5, 2.5), (-2.0, 2.0))


def test_seed_slice_basins_equal_the_recurrence_method_cell_by_cell():
    model = geardyn.GearModel.seed_study(Omega=0.61)
    sb = slice_basins(model, WINDOW, (30, 30))
    ref = geardyn.basins(model, window=WINDOW, resolution=(30, 30), method="recurrence",
                         saddles=False, manifolds=False)
    names = {k: a.label for k, a in enumerate(sb.attractors)}
    ref_names = {a.label: a for a in ref.attractors}
    assert sorted(names.values()) == sorted(ref_names) == ["1-0-0", "1-1-0", "1-1-1"]
    ours = np.vectorize(lambda k: names.get(int(k), "none"))(sb.labels)
    theirs = np.vectorize(lambda k: ref.attractors[int(k)].label if k >= 0 else "none")(
        ref.labels)
    assert np.mean(ours == theirs) >= 0.995
    assert sb.fractions["unresolved"] == 0.0


def test_four_state_slice_labels_are_converged_fates():
    model = TwoClearance()
    sb = slice_basins(model, ((-1.5, 1.5), (-1.5, 1.5)), (8, 8), fixed=[0.0, 0.0, 0.1, 0.0],
                      max_periods=600)
    assert sb.attractors and abs(sum(sb.fractions.values()) - 1.0) < 1e-12
    ds = sb.to_dataset()
    assert ds["labels"].dims == ("y1", "v1")
    # every labelled cell's own trajectory, run on, stays on its attractor's orbit
    (a0, a1), (b0, b1) = sb.window
    for (c1, c2), lab in np.ndenumerate(sb.labels):
        if lab < 0 or (c1 + c2) % 7:
            continue
        y = np.array([a0 + (c1 + 0.5) * (a1 - a0) / 8, b0 + (c2 + 0.5) * (b1 - b0) / 8, 0.1,
                      0.0])
        orb = sb.attractors[lab]
        if sb.kinds[lab] == "chaotic":  # later in the chaotic set's fine cells
            rec = geardyn.strobe(model, y, sb.periods_mapped + 200, record=100).poincare
            assert orb.cells.contains(rec).mean() >= 0.9
            continue
        end = geardyn.strobe(model, y, sb.periods_mapped + 200).y
        pts = geardyn.strobe(model, orb.y0, orb.period, record=orb.period).poincare
        assert np.min(np.max(np.abs(pts - end), axis=1)) < 1e-6
    assert (sb.labels == UNRESOLVED).mean() < 0.5


def test_bad_slice_input():
    names = list(TwoClearance().state_names)
    with pytest.raises(ValueError, match="two different coordinates"):
        slice_basins(TwoClearance(), WINDOW, (4, 4), axes=(0, 0))
    with pytest.raises(ValueError, match="two different coordinates"):
        slice_basins(TwoClearance(), WINDOW, (4, 4), axes=(names[1], 1))
    with pytest.raises(ValueError, match="two different coordinates"):
        slice_basins(TwoClearance(), WINDOW, (4, 4), axes=(0, 4))
    with pytest.raises(ValueError, match=r"axes: unknown coordinate 'x9'.*" + names[0]):
        slice_basins(TwoClearance(), WINDOW, (4, 4), axes=("x9", names[1]))
    with pytest.raises(TypeError, match="axes must be two coordinates"):
        slice_basins(TwoClearance(), WINDOW, (4, 4), axes="y1")
    with pytest.raises(ValueError, match=r"fixed: unknown coordinate 'q'"):
        slice_basins(TwoClearance(), WINDOW, (4, 4), fixed={"q": 0.1})
    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        slice_basins(TwoClearance(), WINDOW, (4, 4), fixed=[0.0, 0.0])
    with pytest.raises(TypeError, match="progress must be None or a callable"):
        slice_basins(TwoClearance(), WINDOW, (4, 4), progress=3)


def test_slice_axes_and_fixed_coordinates_by_name_with_progress():
    """Axes and fixed coordinates by name give the slice of the same indices; the progress
    callback reports cells decided / total, rate and ETA after every batch, ending with every
    cell decided."""
    model = TwoClearance()
    names = list(model.state_names)
    by_index = slice_basins(model, WINDOW, (5, 5), axes=(0, 2), fixed=[0.0, 0.3, 0.0, 0.0],
                            max_periods=300)
    seen = []
    by_name = slice_basins(model, WINDOW, (5, 5), axes=(names[0], names[2]),
                           fixed={names[1]: 0.3}, max_periods=300, progress=seen.append)
    np.testing.assert_array_equal(by_name.labels, by_index.labels)
    assert by_name.axes == by_index.axes == (0, 2)
    np.testing.assert_array_equal(by_name.fixed, by_index.fixed)
    assert seen and all(p.total == 25 for p in seen)
    done = [p.done for p in seen]
    assert done == sorted(done) and 0 <= done[0]
    last = seen[-1]
    unresolved = int(np.sum(by_name.labels == UNRESOLVED))
    assert last.done == 25 - unresolved or last.periods >= 300
    assert all(p.rate >= 0 and p.eta >= 0 and p.elapsed >= 0 for p in seen)
    assert "/25 cells" in str(last) and "ETA" in str(last)


# -- coexisting attractors with the same label --------------------------------------------------
def _stop_orbit():
    from geardyn.models import OneSidedStop

    model = OneSidedStop(gap=0.63, stop_stiffness=20.0, Omega=0.6)
    return model, geardyn.shoot(model, [0.2, 0.5])


def test_fractions_of_two_attractors_with_the_same_label_are_both_kept():
    import dataclasses

    from geardyn.basins import DIVERGED
    from geardyn.basins.slice import SliceBasins

    model, orb = _stop_orbit()
    twin = dataclasses.replace(orb, y0=orb.y0 + 0.5)  # a second attractor, label equal
    labels = np.zeros((4, 4), dtype=np.int64)
    labels[2:] = 1
    labels[0, 0] = DIVERGED
    sb = SliceBasins(model, ((-1, 1), (-1, 1)), (0, 1), np.zeros(2), labels, [orb, twin], 10)
    fr = sb.fractions
    assert sb.names == [orb.label, orb.label + "#2"]
    assert fr[orb.label] == 7 / 16 and fr[orb.label + "#2"] == 8 / 16
    assert fr["diverged"] == 1 / 16 and abs(sum(fr.values()) - 1.0) < 1e-15
    assert list(sb.to_dataset()["attractor_label"].values) == sb.names


def test_a_slice_with_two_coexisting_orbits_of_the_same_label():
    # the symmetric impact pair (force 0) has two stable 1-1-1 orbits, each the other's mirror
    from geardyn.models import ImpactPair

    model = ImpactPair(restitution=0.8, Omega=1.0, damping=0.2)
    sb = slice_basins(model, ((-0.95, 0.95), (-2.0, 2.0)), (6, 6), max_periods=400)
    assert [a.label for a in sb.attractors] == sb.names == ["1-1-1", "1-1-1#2"]
    assert np.max(np.abs(sb.attractors[0].y0 - sb.attractors[1].y0)) > 0.1
    fr = sb.fractions
    assert fr["1-1-1"] == np.mean(sb.labels == 0) and fr["1-1-1#2"] == np.mean(sb.labels == 1)
    assert fr["1-1-1"] > 0 and fr["1-1-1#2"] > 0 and abs(sum(fr.values()) - 1.0) < 1e-12


# -- the slice dataset loads back -----------------------------------------------------------------
#: a y1-y2 slice of TwoClearance through v1 = 0.1, v2 = -0.2: a period-1 orbit and a chaotic set
ROUND_TRIP = dict(window=((-1.0, 1.0), (-0.8, 0.8)), resolution=(6, 4), axes=(0, 2),
                  fixed=[0.0, 0.1, 0.0, -0.2], max_periods=400)


@pytest.fixture(scope="module")
def two_clearance_slice():
    return slice_basins(TwoClearance(), **ROUND_TRIP)


def _assert_same_slice(back, sb):
    assert back.labels.dtype == sb.labels.dtype and np.array_equal(back.labels, sb.labels)
    assert back.fractions == sb.fractions and back.names == sb.names
    assert back.kinds == sb.kinds and back.lyapunov == sb.lyapunov
    assert back.window == sb.window and back.axes == sb.axes
    assert np.array_equal(back.fixed, sb.fixed) and back.periods_mapped == sb.periods_mapped
    assert back.settings == sb.settings
    for a, b in zip(back.attractors, sb.attractors, strict=True):
        assert np.array_equal(a.y0, b.y0) and a.period == b.period and a.label == b.label
        if b.multipliers is not None:
            assert np.array_equal(a.multipliers, b.multipliers) and a.stable == b.stable
        else:  # the chaotic set's cloud and fine cells
            assert np.array_equal(a.points, b.points) and a.cells.m == b.cells.m
            assert np.array_equal(a.cells.keys, b.cells.keys)
            assert np.array_equal(a.cells.excluded, b.cells.excluded)


@pytest.mark.parametrize("name", ["basins.nc", "basins.zarr"])
def test_slice_basins_round_trip_through_a_file(two_clearance_slice, tmp_path, name):
    from geardyn.basins import SliceBasins

    sb = two_clearance_slice
    assert sb.kinds == ["periodic", "chaotic"]
    path = sb.save(tmp_path / name)
    back = SliceBasins.load(path)  # the model from the file's attributes
    assert back.model == sb.model
    _assert_same_slice(back, sb)
    _assert_same_slice(SliceBasins.load(path, model=TwoClearance()), sb)


def test_slice_basins_load_names_what_is_wrong(two_clearance_slice, tmp_path):
    from geardyn.basins import SliceBasins

    sb = two_clearance_slice
    path = sb.save(tmp_path / "basins.nc")
    with pytest.raises(ValueError, match=r"b1 = 0\.5.*b1 = 0\.4"):
        SliceBasins.load(path, model=TwoClearance(b1=0.4))
    with pytest.raises(ValueError, match=r"of TwoClearance, not .*\(OneSidedStop\)"):
        SliceBasins.load(path, model=geardyn.models.OneSidedStop())
    ds = sb.to_dataset()
    del ds.attrs["window"]
    with pytest.raises(ValueError, match="no 'window' attribute"):
        SliceBasins.from_dataset(ds)
    ds = sb.to_dataset()
    ds.attrs = {k: v for k, v in ds.attrs.items() if not k.startswith("model_")}
    with pytest.raises(ValueError, match="no model parameters.*model="):
        SliceBasins.from_dataset(ds)
    # a file of the CLI before the loader: no axes, model parameters, settings or clouds
    old = sb.to_dataset().drop_vars(["attractor_points", "attractor_multiplier_re",
                                     "attractor_multiplier_im"])
    old.attrs = {k: v for k, v in old.attrs.items()
                 if k in ("model", "window", "slice", "fixed", "attractors", "periods_mapped")}
    with pytest.raises(ValueError, match="no 'attractor_points'.*'chaos'"):
        SliceBasins.from_dataset(old, TwoClearance())
    periodic = old.isel(attractor=[0])
    back = SliceBasins.from_dataset(periodic, TwoClearance())
    assert back.axes == (0, 2) and back.window == sb.window and back.names == sb.names[:1]
    assert np.array_equal(back.attractors[0].multipliers, sb.attractors[0].multipliers)
    with pytest.raises(ValueError, match=r"\.txt.*\.nc or \.zarr"):
        SliceBasins.load(tmp_path / "basins.txt")


# -- the CLI: --tol, and its basins.nc loads back -------------------------------------------------
CLI_SLICE = ["basins", "--model", "two_clearance", "--slice", "y1,y2", "--fix", "v1=0.1,v2=-0.2",
             "--window=-1,1,-0.8,0.8", "--resolution", "6x4", "--max-periods", "400"]


def test_cli_slice_tol_reaches_slice_basins_and_its_file_loads(capsys, tmp_path):
    import json

    from geardyn.basins import SliceBasins
    from geardyn.cli.main import run

    assert run(CLI_SLICE + ["--tol", "1e-5", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    back = SliceBasins.load(tmp_path / "basins.nc")
    assert back.settings["tol"] == 1e-5
    ref = slice_basins(TwoClearance(), **ROUND_TRIP, tol=1e-5)
    _assert_same_slice(back, ref)
    assert sorted((r["label"], r["fraction"]) for r in data["census"]) == \
        sorted((k, v) for k, v in ref.fractions.items() if k in ref.names)
    assert run(["basins", "--help"]) == 0
    assert "--tol" in capsys.readouterr().out


BAD_TOL = [
    (["--tol", "0"], ["--tol", "0"]),
    (["--tol", "-1e-7"], ["--tol", "-1e-07", "range"]),
    (["--tol", "nan"], ["--tol", "nan"]),
    (["--tol", "abc"], ["--tol", "abc"]),
    (["--tol", "0.5"], ["--tol", "0.5"]),
]


@pytest.mark.parametrize("extra, needles", BAD_TOL, ids=[" ".join(c[0]) for c in BAD_TOL])
def test_cli_slice_bad_tol(capsys, extra, needles):
    line = check_usage_error(capsys, CLI_SLICE + extra)
    for n in needles:
        assert n in line, (n, line)


def test_cli_tol_belongs_to_the_slice_method(capsys):
    from geardyn.cli.main import run

    assert run(["basins", "--model", "one_sided_stop", "--window=-1,1,-1,1", "--tol", "1e-6"]) == 2
    err = capsys.readouterr().err
    assert "--tol applies to --method slice" in err and len(err.splitlines()) == 1
