"""Chaotic attractors on a basin slice of a d > 2 model (``geardyn.basins.slice_basins``): found
by recurrence in fine cells of the full state space, and the slice dataset's names."""

import numpy as np
import pytest

import geardyn
from geardyn.basins import UNRESOLVED
from geardyn.basins.slice import slice_basins
from geardyn.models import TwoClearance

#: a y1-y2 slice (v1 = v2 = 0) of TwoClearance at its defaults (Omega = 1): one stable period-1
#: orbit and a chaotic attractor (largest exponent ~ +0.029)
WINDOW = ((-1.5, 1.5), (-1.5, 1.5))
N = 16


@pytest.fixture(scope="module")
def chaotic_slice():
    return slice_basins(TwoClearance(), WINDOW, (N, N), axes=(0, 2), max_periods=800)


def _cell_state(sb, c1, c2):
    (a0, a1), (b0, b1) = sb.window
    y = sb.fixed.copy()
    y[sb.axes[0]] = a0 + (c1 + 0.5) * (a1 - a0) / N
    y[sb.axes[1]] = b0 + (c2 + 0.5) * (b1 - b0) / N
    return y


def test_the_chaotic_attractor_of_two_clearance_is_found_and_labelled(chaotic_slice):
    sb = chaotic_slice
    kinds = sb.kinds
    assert "chaotic" in kinds and "periodic" in kinds
    chaos = sb.attractors[kinds.index("chaotic")]
    assert chaos.label == "chaos" and chaos.period == 0
    assert 0.01 < chaos.lyapunov < 0.06  # the largest exponent, per unit tau (~ +0.029)
    assert sb.fractions["unresolved"] <= 0.01  # was ~0.3 with periodic attractors only
    assert sb.fractions["chaos"] > 0.1
    assert chaos.points.shape[1] == 4 and chaos.cells.contains(chaos.points).mean() > 0.99


def test_every_chaotic_cell_is_later_on_the_attractor_by_its_own_trajectory(chaotic_slice):
    sb = chaotic_slice
    k = sb.kinds.index("chaotic")
    chaos = sb.attractors[k]
    cells = np.argwhere(sb.labels == k)
    assert len(cells)
    ys = np.array([_cell_state(sb, c1, c2) for c1, c2 in cells])
    run = geardyn.strobe(sb.model, ys, sb.periods_mapped + 200, record=100)
    for rec in run.poincare:
        assert chaos.cells.contains(rec).mean() >= 0.9
    # and the periodic cells stay on their orbits (no chaotic transient was labelled periodic)
    for (c1, c2), lab in np.ndenumerate(sb.labels):
        if lab < 0 or lab == k or (c1 + c2) % 5:
            continue
        orb = sb.attractors[lab]
        end = geardyn.strobe(sb.model, _cell_state(sb, c1, c2), sb.periods_mapped + 200).y
        pts = geardyn.strobe(sb.model, orb.y0, orb.period, record=orb.period).poincare
        assert np.min(np.max(np.abs(pts - end), axis=1)) < 1e-6


def test_fine_cells_live_in_the_full_state_space():
    from geardyn.basins.slice import FineCells

    rng = np.random.default_rng(1)
    t = rng.uniform(0.0, 2.0 * np.pi, 6000)
    ring = np.column_stack((np.cos(t), np.sin(t), np.zeros_like(t), np.zeros_like(t)))
    cells = FineCells.of_cloud(ring)
    assert cells is not None and cells.contains(ring).mean() == 1.0
    # a second ring with the same (y1, v1) projection, elsewhere in y2: not in the cells
    other = ring.copy()
    other[:, 2] = 0.5
    assert cells.contains(other).mean() == 0.0
    # a point excluded (e.g. a periodic attractor's point) removes its neighbourhood
    ex = cells.excluding(ring[:1])
    assert not ex.contains(ring[:1])[0] and ex.contains(ring).mean() > 0.95
    # records that are not stationary give no cells: a transient drifting in y2, and one
    # spiralling slowly into a point (its later points lie inside the earlier ones' cells)
    drift = ring.copy()
    drift[:, 2] = np.linspace(0.0, 1.0, len(ring))
    assert FineCells.of_cloud(drift) is None
    spiral = ring * np.exp(-3.0 * np.arange(len(ring)) / len(ring))[:, None]
    assert FineCells.of_cloud(spiral) is None


def test_slice_dataset_names_its_labels_like_the_gear_basins(chaotic_slice):
    ds = chaotic_slice.to_dataset()
    assert "labels" in ds and "label" not in ds  # geardyn.basins(...).to_dataset()["labels"]
    assert ds["labels"].dims == ("y1", "y2")
    assert (ds["labels"].values == chaotic_slice.labels).all()
    assert list(ds["attractor_label"].values) == [a.label for a in chaotic_slice.attractors]
    assert list(ds["attractor_kind"].values) == chaotic_slice.kinds
    assert ds.attrs["periods_mapped"] == chaotic_slice.periods_mapped
    assert (chaotic_slice.labels == UNRESOLVED).sum() == round(
        chaotic_slice.fractions["unresolved"] * N * N)


def test_cli_slice_basins_report_the_chaotic_attractor(capsys, tmp_path):
    import xarray as xr

    from test_cli_models import _json_of

    data, _ = _json_of(capsys, ["basins", "--model", "two_clearance", "--slice", "y1,y2",
                                "--fix", "v1=0,v2=0", "--window=-1.5,1.5,-1.5,1.5",
                                "--resolution", "8", "--max-periods", "600", "--json",
                                "--out", str(tmp_path)])
    rows = {r["label"]: r for r in data["census"]}
    assert rows["chaos"]["kind"] == "chaotic" and rows["chaos"]["multipliers"] is None
    assert rows["chaos"]["period"] == 0 and 0.01 < rows["chaos"]["lyapunov"] < 0.06
    assert rows["1-1-1-1-1"]["kind"] == "periodic" and rows["1-1-1-1-1"]["lyapunov"] < 0
    assert data["outcomes"]["unresolved"]["fraction"] <= 0.02
    with xr.open_dataset(tmp_path / "basins.nc") as ds:
        assert ds["labels"].dims == ("y1", "y2") and ds["labels"].shape == (8, 8)
        for k, (lab, kind) in enumerate(zip(ds["attractor_label"].values,
                                            ds["attractor_kind"].values, strict=True)):
            assert kind == rows[lab]["kind"]
            assert np.mean(ds["labels"].values == k) == rows[lab]["fraction"]
    assert (tmp_path / "basins.png").exists()


def test_gear_pair_with_chaos_equals_the_recurrence_method_cell_by_cell():
    # b = 0.2, Omega = 1.62: a chaotic attractor beside the 2-1-1 orbit (the seed's chaos band)
    model = geardyn.GearModel.seed_study(b=0.2, Omega=1.62)
    window = ((-1.5, 2.5), (-2.0, 2.0))
    sb = slice_basins(model, window, (20, 20))
    ref = geardyn.basins(model, window=window, resolution=(20, 20), method="recurrence",
                         saddles=False, manifolds=False)
    assert sorted(a.label for a in sb.attractors) == sorted(a.label for a in ref.attractors) \
        == ["2-1-1", "chaos"]
    ours = np.array([sb.attractors[k].label if k >= 0 else "none" for k in sb.labels.ravel()])
    theirs = np.array([ref.attractors[k].label if k >= 0 else "none"
                       for k in ref.labels.ravel()])
    assert np.mean(ours == theirs) >= 0.99 and sb.fractions["unresolved"] == 0.0
    k = sb.kinds.index("chaotic")
    j = [a.label for a in ref.attractors].index("chaos")
    assert abs(sb.lyapunov[k] - ref.attractors[j].lyapunov) < 0.01


def test_a_state_in_the_cells_of_two_chaotic_sets_counts_for_neither():
    from geardyn.basins.slice import ChaoticAttractor, FineCells
    from geardyn.basins.slice_attractors import SliceAttractors

    rng = np.random.default_rng(2)
    t = rng.uniform(0.0, 2.0 * np.pi, 4000)
    ring = np.column_stack((np.cos(t), np.sin(t), np.zeros_like(t), np.zeros_like(t)))
    shifted = ring + [1.0, 0.0, 0.0, 0.0]  # a second set that crosses the first
    found = SliceAttractors(TwoClearance(), 16, 1e-7)
    for name, cloud in (("chaos", ring), ("chaos#2", shifted)):
        found.chaotic.append(len(found.attractors))
        found.attractors.append(ChaoticAttractor(name, cloud, FineCells.of_cloud(cloud), 0.03,
                                                 cloud[-1]))
    probe = np.array([[-1.0, 0.0, 0.0, 0.0], [2.0, 0.0, 0.0, 0.0],
                      [0.5, np.sqrt(0.75), 0.0, 0.0], [0.5, 0.0, 0.0, 0.0]])
    which, anyset = found.cloud_of(probe)
    assert which.tolist() == [0, 1, -1, -1] and anyset.tolist() == [True, True, True, False]
