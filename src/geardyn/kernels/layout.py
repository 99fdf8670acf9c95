"""Index constants shared by every kernel (parameter vector, regions, statistics, event log).

Parameter vector ``params`` (float64, length ``N_PARAMS``)::

    [zeta, Wm, We, chi, cos(beta), b, Omega, phi]

Regions of the dead-zone ``f(y)`` of half-width ``b``::

    REGION_BACK    = 0   y1 < -b   back-side contact,  f = y1 + b
    REGION_FREE    = 1   |y1| <= b free flight,         f = 0
    REGION_CONTACT = 2   y1 > b    drive-side contact, f = y1 - b

Per-trajectory statistics ``st`` (float64, length ``N_STATS``), accumulated over the periods of
one kernel call:

    ST_P       entries into y1 > b  (impacts p)
    ST_Q       entries into y1 < -b (impacts q)
    ST_YMIN    min of y1 (step ends and exact velocity turning points)
    ST_YMAX    max of y1
    ST_GPLUS   signed distance y1 - b at the turning point nearest to y1 = b (1e300 if none)
    ST_GMINUS  signed distance y1 + b at the turning point nearest to y1 = -b (1e300 if none)
    ST_NLOG    number of events written to the event log (may exceed its capacity)
    ST_STATUS  0 ok, STATUS_DIVERGENT, STATUS_EVENT_OVERFLOW

Event log rows ``log[i] = (tau, y1, y2, kind)`` with ``kind`` one of the ``EV_*`` values.
"""

P_ZETA, P_WM, P_WE, P_CHI, P_COSB, P_B, P_OMEGA, P_PHI = 0, 1, 2, 3, 4, 5, 6, 7
N_PARAMS = 8

REGION_BACK, REGION_FREE, REGION_CONTACT = 0, 1, 2

ST_P, ST_Q, ST_YMIN, ST_YMAX, ST_GPLUS, ST_GMINUS, ST_NLOG, ST_STATUS = 0, 1, 2, 3, 4, 5, 6, 7
N_STATS = 8
NO_TURNING_POINT = 1e300

STATUS_OK = 0
STATUS_DIVERGENT = 1
STATUS_EVENT_OVERFLOW = 2

# event kinds in the log
EV_TURNING = 0  # velocity turning point y2 = 0
EV_ENTER_CONTACT = 1  # crossing y1 = b upwards (impact, p)
EV_LEAVE_CONTACT = 2  # crossing y1 = b downwards (separation)
EV_ENTER_BACK = 3  # crossing y1 = -b downwards (back-side impact, q)
EV_LEAVE_BACK = 4  # crossing y1 = -b upwards

MAX_EVENTS_PER_STEP = 64
