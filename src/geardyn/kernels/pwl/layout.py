"""Named layout of the generic kernels: the kernel tuple, the workspace, the statistics vector,
the event log's kinds, the status codes and the tolerances every kernel shares.

Kernel tuple ``P`` (built by ``geardyn.flow.flow_tables``), 18 entries, read by name
(``P[P_NORMALS]``)::

    P = (coef, endmap, rates, normals, offsets, lookup, signs, harm, resets, rvel,
         stick_map, stick_of, hw, stab, first, unique, slide_map, slide_proj)

``coef``/``endmap`` are the step propagators of every region (``tables.build_tables``), ``rates``
the surface rates at the grid points, ``normals`` (m, d) / ``offsets`` (m,) the surfaces
``n_i . x = c_i``; ``lookup`` maps a sign code to a region, ``signs`` (R, m) the regions' sign
vectors (sticking regions carry their base region's); ``harm`` the fields' harmonics;
``resets`` (m, 2) the restitution on reaching surface i from side -1 (column 0) or +1 (column 1),
-1 where none; ``rvel`` (m,) the velocity coordinate ``n_i . x'``; ``stick_map`` (m, 2, R_free)
the sticking region entered from a base region (-1: no sticking); ``stick_of`` (R, 4) for each
constrained region (surface, kind, base region, other region): kind 0 / 1 sticking on a stop
reached from side -1 / +1, kind 2 sliding between the base (side -1) and the other region (side
+1), surface -1 for a free region; ``slide_map`` (m, R_free) the sliding region entered on
surface i from a free region (-1 none, -2 sliding there is not supported), ``slide_proj``
(n_sliding, d, d) the projection of each sliding region (the last ones); ``hw`` = (h,
Omega); ``stab`` (n_steps, R, U, d + 1, nc) the theta-polynomials of ``n . x`` for the U distinct
normals (``tables.build_surface_tables``), ``first`` / ``unique`` (m,) for each surface the first
surface with the same normal and the index of its normal among the distinct ones
(``tables.surface_normal_classes``).

Workspace ``W`` of one trajectory (``step.make_workspace``), 21 entries, read by name
(``W[W_SV]``); ``sv`` (8, m) has the rows ``SV_*`` below.
"""

from numba import njit

# -- the kernel tuple ------------------------------------------------------------------------------
(P_COEF, P_ENDMAP, P_RATES, P_NORMALS, P_OFFSETS, P_LOOKUP, P_SIGNS, P_HARM, P_RESETS, P_RVEL,
 P_STICK_MAP, P_STICK_OF, P_HW, P_STAB, P_FIRST, P_UNIQUE, P_SLIDE_MAP, P_SLIDE_PROJ) = range(18)
N_TABLES = 18

# -- the workspace of one trajectory ---------------------------------------------------------------
#: virtual state, its state-transition matrix, surface polynomials and their derivatives (m, nc),
#: the affine maps of the old and the new region at an event, the states and fields at an event,
#: saltation and elimination scratch, per-surface scalars ``sv`` (8, m), surface values and
#: derivatives at the current theta (2, m), the grid state and tangent of ``run_period_ws``, the
#: surface values and rates at the current and next grid point (4, m), an empty trace, the armed
#: noise bands (m,)
(W_W, W_JW, W_SC, W_DSC, W_PHI, W_PHIN, W_XM, W_XP, W_FM, W_FP, W_SALT, W_TMP, W_LU, W_RHS, W_SV,
 W_PA, W_XN, W_JT, W_PV, W_NO_TRACE, W_BAND) = range(21)
N_WORK = 21

#: rows of ``sv``: theta of the surface's last turning point, its crossing candidate, ``s_i`` and
#: ``s_i'`` at theta = 1, its offset-free constant term, the (start, root, method) of its
#: turning-point search in the current event iteration
(SV_TURNED, SV_CANDIDATE, SV_END, SV_END_RATE, SV_CONST, SV_TP_START, SV_TP_ROOT,
 SV_TP_METHOD) = range(8)

# -- tolerances and limits -------------------------------------------------------------------------
MAX_EVENTS_PER_STEP = 4096
#: trajectories per work item of ``strobe_batch`` (one workspace per item)
BATCH_CHUNK = 32
#: a chatter sequence is accumulated (``accumulation_time``) once its predicted remaining time
#: ``2 v+ / (|a| (1 - r))`` is below this fraction of a grid step, or once its next flight
#: rises less than ``ACC_NOISE`` noise bands above the stop (no longer resolvable)
ACC_WINDOW = 1e-3
ACC_NOISE = 1e3
#: after a turning point of a surface function the next one is sought from this theta later
TURNING_GAP = 1e-7
NO_TURNING_POINT = 1e300
#: the noise band of a surface function: ``delta_i = NOISE_KAPPA * eps * scale_i`` with
#: ``scale_i = |c_i| + sum_p |n_ip x_p|`` (``noise_band``)
NOISE_KAPPA = 256.0
EPS = 2.220446049250313e-16

STATUS_OK = 0
STATUS_DIVERGENT = 1
STATUS_EVENT_OVERFLOW = 2
STATUS_FORBIDDEN = 3
STATUS_SLIDING_UNSUPPORTED = 4

EV_TURNING = 0
EV_CROSSING = 1
EV_IMPACT = 2
EV_STICK = 3
EV_RELEASE = 4
EV_CHATTER = 5
EV_SLIDE = 6
EV_SLIDE_EXIT = 7


# -- statistics layout (m surfaces) -------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def n_stats(m):
    """Length of the statistics vector: crossings (2m: surface i, direction -/+), s_min (m),
    s_max (m) (the range of ``n_i . x - c_i``: step ends, turning points and event states),
    grazing distance (m), impacts that belong to chatter sequences (2m, as the crossings),
    chatter sequences per surface (m), sticking phases, chatter sequences, log count, status,
    the current impact run (surface, impacts), sliding phases."""
    return 8 * m + 7


@njit(cache=True, error_model="numpy")
def st_cross(i, direction):
    return 2 * i + (1 if direction > 0 else 0)


@njit(cache=True, error_model="numpy")
def st_smin(m, i):
    return 2 * m + i


@njit(cache=True, error_model="numpy")
def st_smax(m, i):
    return 3 * m + i


@njit(cache=True, error_model="numpy")
def st_graze(m, i):
    return 4 * m + i


@njit(cache=True, error_model="numpy")
def st_chrun(m, i, direction):
    """Impacts on surface i (direction as ``st_cross``) that belong to a chatter sequence: the
    uninterrupted run of impacts on one stop that ends in sticking."""
    return 5 * m + 2 * i + (1 if direction > 0 else 0)


@njit(cache=True, error_model="numpy")
def st_chseq(m, i):
    """Chatter sequences (runs of impacts ending in sticking) on surface i."""
    return 7 * m + i


@njit(cache=True, error_model="numpy")
def st_stick(m):
    return 8 * m


@njit(cache=True, error_model="numpy")
def st_chatter(m):
    """Chatter sequences whose accumulation point was computed (``accumulation_time``)."""
    return 8 * m + 1


@njit(cache=True, error_model="numpy")
def st_nlog(m):
    return 8 * m + 2


@njit(cache=True, error_model="numpy")
def st_status(m):
    return 8 * m + 3


@njit(cache=True, error_model="numpy")
def st_run(m):
    """The surface of the current run of impacts (-1: none); ``st_run(m) + 1`` its impacts."""
    return 8 * m + 4


@njit(cache=True, error_model="numpy")
def st_slide(m):
    return 8 * m + 6

