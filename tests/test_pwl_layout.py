"""The named layout of the generic kernels (``geardyn.kernels.pwl.layout``) against what builds
the kernel tuple (``geardyn.flow.flow_tables``), the workspace (``make_workspace``) and the
statistics vector (``n_stats`` and the ``st_*`` indices)."""

from __future__ import annotations

import numpy as np
import pytest

from geardyn.flow import flow_tables
from geardyn.kernels.pwl import layout as L
from geardyn.kernels.pwl.flow import make_workspace
from geardyn.models import ImpactPair, LateralTorsionalGear, TwoClearance


@pytest.mark.parametrize("model", [TwoClearance(), ImpactPair(),
                                   LateralTorsionalGear(Omega=0.61, c1=0.05, c2=0.05)],
                         ids=type)
def test_kernel_tuple_entries_by_name(model):
    tab = flow_tables(model)
    P = tab.P
    desc = model.description
    assert len(P) == L.N_TABLES
    m, d = desc.normals.shape
    assert np.array_equal(P[L.P_NORMALS], desc.normals)
    assert np.array_equal(P[L.P_OFFSETS], desc.offsets)
    assert np.array_equal(P[L.P_LOOKUP], desc.lookup)
    assert np.array_equal(P[L.P_RESETS], desc.resets)
    assert np.array_equal(P[L.P_RVEL], desc.reset_velocity)
    assert np.array_equal(P[L.P_STICK_OF], desc.stick_of)
    assert np.array_equal(P[L.P_SLIDE_MAP], desc.sliding)
    assert P[L.P_HW][1] == desc.Omega
    assert P[L.P_HW][0] * tab.n_steps == pytest.approx(model.period, rel=1e-14)
    assert P[L.P_COEF].shape[:2] == (tab.n_steps, desc.stick_of.shape[0])
    assert P[L.P_COEF].shape[2] == tab.degree + 1
    assert P[L.P_COEF].shape[3:] == (d, d + 1)
    assert P[L.P_ENDMAP].shape == (tab.n_steps, desc.stick_of.shape[0], d, d + 1)
    assert P[L.P_RATES].shape[0] == tab.n_steps + 1
    assert P[L.P_SIGNS].shape == (desc.stick_of.shape[0], m)
    assert P[L.P_FIRST].shape == P[L.P_UNIQUE].shape == (m,)
    assert P[L.P_STAB].shape[2] == int(P[L.P_UNIQUE].max()) + 1
    assert P[L.P_HARM].shape[-2:] == (d + 1, d + 1)  # augmented fields


def test_workspace_entries_by_name():
    P = flow_tables(TwoClearance()).P
    m, d = P[L.P_NORMALS].shape
    nc = P[L.P_COEF].shape[2]
    W = make_workspace(P, d)
    assert len(W) == L.N_WORK
    shapes = {L.W_W: (d,), L.W_JW: (d, d), L.W_SC: (m, nc), L.W_DSC: (m, nc),
              L.W_PHI: (d, d + 1), L.W_PHIN: (d, d + 1), L.W_XM: (d,), L.W_XP: (d,),
              L.W_FM: (d,), L.W_FP: (d,), L.W_SALT: (d, d), L.W_TMP: (d, d), L.W_LU: (d, d),
              L.W_RHS: (d, 1), L.W_SV: (8, m), L.W_PA: (2, m), L.W_XN: (d,), L.W_JT: (d, d),
              L.W_PV: (4, m), L.W_NO_TRACE: (0, d), L.W_BAND: (m,)}
    assert sorted(shapes) == list(range(L.N_WORK))
    for k, shape in shapes.items():
        assert W[k].shape == shape, k
    assert max(L.SV_TURNED, L.SV_CANDIDATE, L.SV_END, L.SV_END_RATE, L.SV_CONST, L.SV_TP_START,
               L.SV_TP_ROOT, L.SV_TP_METHOD) == W[L.W_SV].shape[0] - 1


@pytest.mark.parametrize("m", [1, 2, 6])
def test_statistics_indices_partition_the_vector(m):
    """Every slot of the statistics vector (length ``8 m + 7``) has exactly one name."""
    idx = []
    for i in range(m):
        for direction in (-1, 1):
            idx += [L.st_cross(i, direction), L.st_chrun(m, i, direction)]
        idx += [L.st_smin(m, i), L.st_smax(m, i), L.st_graze(m, i), L.st_chseq(m, i)]
    idx += [L.st_stick(m), L.st_chatter(m), L.st_nlog(m), L.st_status(m), L.st_run(m),
            L.st_run(m) + 1, L.st_slide(m)]
    assert L.n_stats(m) == 8 * m + 7
    assert sorted(idx) == list(range(L.n_stats(m)))
