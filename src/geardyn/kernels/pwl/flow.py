"""The exact flow of a forced piecewise-linear model: steps, events, periods, batches.

The kernels are split by job: ``layout`` (the kernel tuple ``P``, the workspace ``W``,
the statistics vector and the event kinds, read by name), ``horner`` (the propagators and the
surface polynomials), ``surfaces`` (sides, noise bands, fields at a state), ``contact``
(release, chatter accumulation, sliding entry and exit), ``events`` and ``step`` (one grid
step and its event loop), ``period`` (one period on the grid) and ``batch`` (orbits, batches,
dense trajectories, the Lyapunov spectrum).  This module is their front: every name the rest
of geardyn reads from the generic kernels is here.

A step that stays in its region, keeps the sign of every surface rate ``n_i . x'`` and whose
cubic Hermite interpolant of ``n_i . x`` hides no pair of turning points is one exact affine
map.  Any other step is resolved exactly (``resolve_step``): on the virtual-state polynomial
``x(theta) = Phi_r(theta) w + c_r(theta)`` the turning points of every surface function
``s_i = n_i . x - c_i`` and its crossings are roots found by safeguarded Newton; the earliest
event is applied and the step goes on.  At a crossing the state-transition matrix jumps by the
saltation matrix

    S = R + (f+ - R f-) n_i^T / (n_i . f-),

with ``R`` the reset's matrix (identity without reset, ``I - (1 + r) e_v e_v^T`` for an impact
with restitution ``r``).

Contact bookkeeping.  Every event that puts the state on a stop puts it there exactly: an
impact, the start of sticking and a release set ``x[p] = c`` (an impact surface is a coordinate
surface) and sticking and release the normal velocity to 0, to the bit, and a sticking region's
virtual state carries them exactly (its propagator keeps them).  The virtual state that
continues after an event is reconstructed through the new region's propagator, so the surface
polynomials reproduce the event state only to rounding: right after an event, and at the start
of a step, the surfaces the state lies on within ``delta_i = NOISE_KAPPA eps (|c_i| + |n_i|_1
|x|_inf)`` (``noise_band``, 256 eps times the size of the terms of ``s_i``) have their noise
band armed for the rest of the step, and a crossing of such a surface is taken only where the
surface function lies beyond it by more than ``delta_i`` (``beyond``).  An excursion shallower
than that is rounding, never a crossing: without the band a state released one ulp beyond its
stop started thousands of zero-speed impacts at one instant.

Sticking and chatter.  An impact whose post-impact field presses into a stop that allows
sticking (normal acceleration ``a < 0`` towards it) starts sticking at once when the speed
after it is zero (restitution 0, or a contact at zero speed).  Otherwise its flights are
resolved as impacts while they can be, and the sequence is accumulated once its predicted
remaining time ``2 v+ / (|a| (1 - r))`` is below ``ACC_WINDOW`` of a grid step or its next
flight rises less than ``ACC_NOISE`` noise bands: ``accumulation_time`` sums the remaining
flights under the local field (closed form under a constant field, first order in its rate
otherwise) and the sticking phase is logged from that accumulation point; the constrained
flow holds the stuck state from the last resolved impact on (within the window the true state
is within the sequence's amplitude, ``v+`` in velocity, of the stuck one).  The uninterrupted
run of impacts on one stop that ends in sticking is one chatter sequence: its impacts are
counted apart (``st_chrun``) so that orbit labels count the sequence, not the impacts resolved
before its accumulation point.  The state-transition matrix enters sticking through
``S = R + (f_s - R f-) n^T / (n . f-)`` with ``R = I - e_v e_v^T`` written in closed form
(column p: ``-A[o, v]`` in the rows o of the other coordinates, zero in rows p and v), which is
also its limit at a zero-speed contact; release has ``S = I`` (the free and the constrained
field agree where the normal acceleration vanishes).  The stuck state stays on the stop until
the normal acceleration of the free field, ``a(tau)``, turns away from it; that release time is
a root of ``a`` located by bracketing on 8 sub-intervals per step and the Illinois method.

Sliding. A sliding region (``Description``, ``models.description._sliding_regions``) is a
constrained region like sticking: its field is ``P f-`` with ``P = I - u n^T / (n . u)`` for a field
jump ``f+ - f- = u phi`` along a constant direction, Filippov's convex combination. A crossing of
its surface enters it when the new side's field points back into the surface by more than the
rounding of the normal rates, ``sigma n . f_new < -NOISE_KAPPA eps sum_a |n_a| (|f-_a| + |f+_a|)``;
the crossing is then not counted, the state is put on the surface and the state-transition matrix
jumps by the entry saltation ``S = I + (f_s - f-) n^T / (n . f-)``, which for such a jump is ``P``
itself (``(f_s - f-) / (n . f-) = -u / (n . u)`` from either side), so ``P`` is used: exact, and
bounded at a tangential entry. Sliding ends at the first root of ``max(-n . f-, n . f+)`` along the
sliding flow (``release_function``, located like a release) into the side whose field then points
away, with ``S = I``. A crossing whose new side points back on a surface with ``slide_map`` -2 stops
the trajectory with ``STATUS_SLIDING_UNSUPPORTED``.

Cost.  A resolved step allocates nothing: every scratch array lives in the trajectory's workspace
(``step.make_workspace``, allocated once per trajectory by the batch and orbit kernels;
``resolve_step`` / ``run_period`` are the same kernels with a fresh workspace).  The surface
polynomials come from the precomputed surface tables (one small dot product per coefficient and
distinct normal; surfaces with the same normal, such as ``y = +-b``, share every coefficient but
the constant one and their turning-point roots), their values at theta = 1 are computed once per
polynomial, and the state at a turning point is evaluated only when the event log has room.
Horner evaluations run in scalar accumulators (no store and reload per coefficient), a step
that stays in its region reuses the rate of an earlier surface with the same normal, and
``strobe_batch`` allocates one workspace per chunk of ``BATCH_CHUNK`` trajectories.  Without
an event log, a step where only the surfaces of one normal turn (an extremum of a displacement
between its crossings) goes to ``turning_step``, which computes that normal's
polynomials only and records the turning point as ``resolve_step_ws`` would, handing the step
over to it for anything else.  These change no arithmetic: results are bitwise those of the
plain formulation (``tests/test_models.py::test_generic_flow_equals_stored_outputs``,
``test_batch_turning_steps_equal_resolved_steps``).  The kernels use numba's
``error_model="numpy"`` (IEEE division without ZeroDivisionError checks; the divisors that
can vanish, a Newton derivative or a crossing rate, are tested before dividing).  The kernels
that run per step or per period (``run_period_ws``, ``turning_step``, ``affine_at``, the release
search, ``run_batch_row``) are compiled without numba's reference-counting runtime
(``geardyn.kernels.STEP_KERNEL``): unpacking the kernel tuple and the workspace cost an atomic
increment and decrement per array and call, a third of the run time.
"""


from ..stepper import hermite_vertex
from .batch import lyapunov_spectrum, orbit_map, run_batch_row, sample_trajectory, strobe_batch
from .contact import (
    accumulation_time,
    chatter_accumulates,
    points_back,
    release_function,
    release_time,
    sliding_exit,
)
from .events import crossing_event, impact_event, next_event, record_turning, saltation
from .horner import (
    affine_at,
    apply_affine,
    class_coefs,
    peval,
    peval_all,
    proot,
    solve_in_place,
    surface_coefs,
)
from .layout import (
    ACC_NOISE,
    ACC_WINDOW,
    BATCH_CHUNK,
    EPS,
    EV_CHATTER,
    EV_CROSSING,
    EV_IMPACT,
    EV_RELEASE,
    EV_SLIDE,
    EV_SLIDE_EXIT,
    EV_STICK,
    EV_TURNING,
    MAX_EVENTS_PER_STEP,
    NO_TURNING_POINT,
    NOISE_KAPPA,
    STATUS_DIVERGENT,
    STATUS_EVENT_OVERFLOW,
    STATUS_FORBIDDEN,
    STATUS_OK,
    STATUS_SLIDING_UNSUPPORTED,
    TURNING_GAP,
    n_stats,
    st_chatter,
    st_chrun,
    st_chseq,
    st_cross,
    st_graze,
    st_nlog,
    st_run,
    st_slide,
    st_smax,
    st_smin,
    st_status,
    st_stick,
)
from .period import reset_stats, run_period, run_period_ws, start_region
from .step import make_workspace, resolve_step, resolve_step_ws, turning_step
from .surfaces import (
    arm_bands,
    axis_of,
    beyond,
    field_column,
    field_value,
    flipped_code,
    log_event,
    noise_band,
    note_range,
    note_turning,
    on_surface,
    outside,
    parallel,
    region_of,
    surface_value,
)

__all__ = [
    "ACC_NOISE",
    "ACC_WINDOW",
    "BATCH_CHUNK",
    "EPS",
    "EV_CHATTER",
    "EV_CROSSING",
    "EV_IMPACT",
    "EV_RELEASE",
    "EV_SLIDE",
    "EV_SLIDE_EXIT",
    "EV_STICK",
    "EV_TURNING",
    "MAX_EVENTS_PER_STEP",
    "NOISE_KAPPA",
    "NO_TURNING_POINT",
    "STATUS_DIVERGENT",
    "STATUS_EVENT_OVERFLOW",
    "STATUS_FORBIDDEN",
    "STATUS_OK",
    "STATUS_SLIDING_UNSUPPORTED",
    "TURNING_GAP",
    "accumulation_time",
    "affine_at",
    "apply_affine",
    "arm_bands",
    "axis_of",
    "beyond",
    "chatter_accumulates",
    "class_coefs",
    "crossing_event",
    "field_column",
    "field_value",
    "flipped_code",
    "hermite_vertex",
    "impact_event",
    "log_event",
    "lyapunov_spectrum",
    "make_workspace",
    "n_stats",
    "next_event",
    "noise_band",
    "note_range",
    "note_turning",
    "on_surface",
    "orbit_map",
    "outside",
    "parallel",
    "peval",
    "peval_all",
    "points_back",
    "proot",
    "record_turning",
    "region_of",
    "release_function",
    "release_time",
    "reset_stats",
    "resolve_step",
    "resolve_step_ws",
    "run_batch_row",
    "run_period",
    "run_period_ws",
    "saltation",
    "sample_trajectory",
    "sliding_exit",
    "solve_in_place",
    "st_chatter",
    "st_chrun",
    "st_chseq",
    "st_cross",
    "st_graze",
    "st_nlog",
    "st_run",
    "st_slide",
    "st_smax",
    "st_smin",
    "st_status",
    "st_stick",
    "start_region",
    "strobe_batch",
    "surface_coefs",
    "surface_value",
    "turning_step",
]
