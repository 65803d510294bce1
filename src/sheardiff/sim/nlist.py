"""Per-particle neighbour lists in the frozen shear frame, kept complete by shell events.

Frozen frame. A global rebuild at time ``t_b`` fixes the reference strain; ``s = gamma (t - t_b)``
is the strain since then and ``S(s) = I + s e1 e2^T`` the affine shear map. Mapped back by
``S(s)^-1`` the Lees-Edwards images form a FIXED triclinic lattice: the image vector
``(delta(t), L, 0)`` becomes ``(delta(t) - s L, L, 0) = (delta_b, L, 0) mod L e1`` with
``delta_b = delta(t_b)``, so minimum images in the frozen frame are taken with ``delta_b`` at all
times (:func:`.box.min_image`).

Reference points. Particle ``i`` is (re)listed at some time ``t1`` (strain ``s1``): its reference
point is ``Yhat_i = S(s1)^-1 X_i(t1)`` (any image of the position), and its excursion is

    e_i(t) = X_i(t) - S(s) Yhat_i = X_i(t) - X_i(t1) - (s - s1) X2_i(t1) e1
           = (P_i(t) - P_i(t1)) + gamma (int_{t1}^t (P2_i - P2_i(t1)) dt') e1,

``P`` the peculiar displacement (``State.disp``), so ``e_i(t1) = 0`` and ``e_i`` is the old
pair-list excursion ``d_i`` restarted at ``t1``: the record keeps ``pref_i = P_i(t1)`` and
``q_i = int_{t1}^t (P2_i - pref2_i) dt``. In free flight ``e_i`` moves on a straight line with
the constant rate ``w_i = C_i + gamma (P2_i - pref2_i) e1 = v_i - gamma X2_i(t1) e1``. Exactly,

    r_ij(t) = S(s) (Yhat_i - Yhat_j) + e_i(t) - e_j(t)     (matching images).

Criterion. Contact ``|r_ij| = 2a`` at strain ``s`` needs ``|S(s) d| <= 2a + |e_i| + |e_j|`` with
``d = Yhat_i - Yhat_j`` (minimum image). With a strain horizon ``s_max`` and a shell radius
``delta_shell``, a pair listed (or re-listed) at strain ``s1`` needs to be listed only if it can
touch before the horizon: ``j`` is listed as a neighbour of ``i`` iff

    min over s in [s1, s_max] of |S(s) d| < rho = 2a + 2 delta_shell        (the swept criterion,
                                                                             :func:`.cells.swept_dist2`)

(``s1 = 0`` at a global rebuild; ``s1`` the strain of a shell event at a re-listing, whose pairs
are decided afresh), so a pair not listed cannot touch while ``|e_i|, |e_j| <= delta_shell`` and
``s1 <= s <= s_max``. The set of such ``d`` is the ball of radius ``rho`` swept by the shear, of
volume ``(4/3) rho^3 (pi + s_max - s1)``; it lies inside the sphere ``|d| < R = rho /
sigma_min(s_max)`` (``|S r| >= sigma_min(s) |r|``, :func:`.cells.sigma_min`, decreasing in
``|s|``), of volume ``(4 pi / 3) rho^3 / sigma_min(s_max)^3``, which bounds the cells. The sphere
was the criterion up to 0.6.5: in steady shear it listed 18 % more pairs than the swept criterion
at St 5, phi 0.15 (``s_max`` 0.125; 9.66 against 8.17 per particle) and 9 % more at St 10, phi 0.30
(``s_max`` 0.08); both lists are complete, so the collisions are the same to the bit
(``tests/sim/test_nlist.py``).

Shell events. The engine keeps ``|e_i| <= delta_shell`` exactly: ``|e_i(t)| = delta_shell`` is a
quadratic in ``t`` (:func:`shell_time`) whose root is an event of the in-step calendar; at that
instant ``i`` is re-listed (:func:`relist`): a new ``Yhat_i`` (``e_i = 0``), ``i`` removed from
its old neighbours' lists, its new neighbours found from a cell list over the ``Yhat`` (cells of
side ``>= R`` in the frozen box, 27-cell stencil less the cells farther than ``R``, the row
across the x2 boundary shifted by ``delta_b``) and entered in both lists. The strain horizon is kept by a global rebuild
(:func:`rebuild`: new ``t_b``, every particle listed afresh, optional spatial sort) before the
strain since ``t_b`` would pass it (the engine cuts a drift there if needed). Each list has its own
horizon (``NeighbourList.horizon``, with the cells ``radius``, ``n_cells`` sized for it), chosen at
a rebuild at a step start from the state (:func:`choose_horizon`: the time in which a particle of
the rms peculiar speed crosses :data:`HORIZON_EXCURSION` shell widths, in whole steps or whole
fractions of a step, at most ``s_cap``); with ``HORIZON_EXCURSION = 0`` it is the fixed ``s_max``
(:func:`strain_horizon`) rounded down to whole steps (:func:`fitted_horizon`). Without shear the
lists need no rebuild, but the same rule refreshes them after that time, in whole steps: a
rebuild re-lists a particle far cheaper than its shell event would.

Capacity. ``nbr`` has a fixed number of columns; a list that would overflow is reported
(:data:`LIST_OVERFLOW`) before anything is written, the caller enlarges the record
(:func:`grow`) and commits again: a pair is never dropped.

Roundoff: the radius is computed with ``delta_shell (1 + 1e-9) + 1e-12`` and ``s_max (1 + 1e-9)``,
far above the ~1e-13 a roundoff of the accumulated ``x, P, q`` and of the event times.
"""
from __future__ import annotations

import enum
import math
from typing import NamedTuple

import numpy as np
from numba import njit

from sheardiff._jit import JIT_FLAGS
from sheardiff.sim.box import min_image
from sheardiff.sim.cells import _bin, n_cells, pair_rows, sigma_min, swept_dist2

#: Shell radius bounds: ``delta_shell = clip(mean free path, SHELL_MIN, SHELL_MAX)``. [a]
SHELL_MIN = 0.8
SHELL_MAX = 0.9
#: Strain horizon between global rebuilds in shear: ``S_MAX`` at ``phi >= DENSE_PHI``, else
#: ``S_MAX_DILUTE`` (fewer collisions per unit strain amortise each rebuild less). [-]
S_MAX = 0.08
S_MAX_DILUTE = 0.2
#: Relative margin of a horizon fitted to whole steps (:func:`fitted_horizon`): above the roundoff
#: of ``t_b + s_max / gamma - t`` at the longest run times (1e-16 t against 1e-6 dt). [-]
HORIZON_MARGIN = 1e-6
DENSE_PHI = 0.2
#: Adaptive strain horizon (:func:`choose_horizon`): a list built at a step start lasts the time
#: ``t_h = HORIZON_EXCURSION delta_shell / u`` in which a particle of the rms peculiar speed ``u``
#: (measured then) moves this many shell widths, fitted to whole steps or whole fractions of a
#: step. Rebuilds re-list every particle at ~200 ns each (the cell scan of ``pair_rows``), a shell
#: event one particle at ~1 us, so the list should end before the excursions reach the shell. At
#: L 48 (benchmarks/README.md, 0.6.6) the fastest fixed horizon had ``u t_h / delta`` = 0.55-0.85 at
#: St 5 and 10, phi 0.05-0.30, and 0.5-1.2 at St 1, phi 0.05 and 0.30. 0 = the fixed horizon
#: :func:`strain_horizon` (the rule up to 0.6.5). [-]
HORIZON_EXCURSION = 0.65
#: Longest adaptive horizon (quenched states, cold starts): the cells are sized for the list's
#: own horizon, but a long one lists more pairs (``pi + s_max``) and costs shell events. [-]
S_MAX_ADAPTIVE = 0.5
#: Range of a shell width given by the caller (``shell_geometry(..., delta=)``). [a]
SHELL_WIDTH_RANGE = (0.05, 4.0)
#: First guess of the neighbour capacity per particle (grown on overflow). [-]
INITIAL_CAPACITY = 16


class ListStatus(enum.IntFlag):
    """Status of a neighbour-list operation (bit flags)."""

    OK = 0
    OVERFLOW = 1  # a row would exceed the capacity: enlarge (grow) and commit again


LIST_OK = int(ListStatus.OK)
LIST_OVERFLOW = int(ListStatus.OVERFLOW)


class ShellGeometry(NamedTuple):
    """Parameters of the list criterion (module docstring): the fixed horizon ``s_max`` and its
    cells, and the cap ``s_cap`` of the adaptive horizon (:func:`choose_horizon`).

    radius : bound ``R`` on the frozen-frame separation of a listed pair (the cells' least side). [a]
    delta_shell : largest excursion ``|e_i|`` before a shell event. [a]
    s_max : strain horizon between global rebuilds (``inf`` without shear). [-]
    n_cells : cells per side of the frozen-frame cell list (side ``L/n >= R``). [-]
    reach : ``2a + 2 delta_shell`` with the roundoff margins: the swept distance below which a
        pair is listed. [a]
    s_cap : longest adaptive horizon, fitted to whole steps; its cells fit the box. [-]

    (The criterion's strain window of a list of horizon ``s`` ends at :func:`list_strain_of`;
    ``radius`` is :func:`horizon_radius` of ``s_max``.)
    """

    radius: float
    delta_shell: float
    s_max: float
    n_cells: int
    reach: float
    s_cap: float


class NeighbourList(NamedTuple):
    """Per-particle neighbour lists with their reference points (all arrays; numba record).

    yhat : reference points ``Yhat_i`` wrapped into the frozen box, (N, 3). [a]
    pref : peculiar displacement at the last listing ``P_i(t1)``, (N, 3). [a]
    q : ``int_{t1}^t (P2_i - pref2_i) dt``, (N,). [a time]
    nbr : neighbours of i in ``nbr[i, :nn[i]]`` (symmetric), (N, capacity), int32 (half the
        memory traffic of the rows, the engine's main cache load). [-]
    nn : neighbour counts, (N,). [-]
    cell_of : frozen-frame cell of ``yhat_i``, (N,). [-]
    head, nxt, prv : doubly linked particle lists of the cells, (n_cells^3,), (N,), (N,). [-]
    t_b : global reference time, (1,). [1/gamma]
    delta_b : Lees-Edwards offset at ``t_b``, (1,). [a]
    valid : 1 when the lists are complete for the current state, (1,). [-]
    n_relist : shell events since the last global rebuild, (1,). [-]
    horizon : strain horizon of this list, ``s_max`` of the criterion from ``t_b`` (chosen at the
        rebuild, :func:`choose_horizon`); without shear the time after which the list is
        refreshed (``inf``: never), (1,). [-; time without shear]
    radius : bound ``R`` on a listed pair's frozen-frame separation at that horizon, (1,). [a]
    n_cells : cells per side of the frozen-frame cell list (side ``L/n >= radius``; ``head``
        holds room for the most cells any horizon can have), (1,). [-]
    """

    yhat: np.ndarray
    pref: np.ndarray
    q: np.ndarray
    nbr: np.ndarray
    nn: np.ndarray
    cell_of: np.ndarray
    head: np.ndarray
    nxt: np.ndarray
    prv: np.ndarray
    t_b: np.ndarray
    delta_b: np.ndarray
    valid: np.ndarray
    n_relist: np.ndarray
    horizon: np.ndarray
    radius: np.ndarray
    n_cells: np.ndarray


def empty_list(N: int, nc: int, capacity: int | None = None) -> NeighbourList:
    """An invalid (to be rebuilt) list for ``N`` particles and at most ``nc^3`` cells (capacity
    default :data:`INITIAL_CAPACITY`)."""
    capacity = INITIAL_CAPACITY if capacity is None else int(capacity)
    return NeighbourList(np.zeros((N, 3)), np.zeros((N, 3)), np.zeros(N), np.zeros((N, capacity), dtype=np.int32),
                         np.zeros(N, dtype=np.int64), np.zeros(N, dtype=np.int64), -np.ones(nc**3, dtype=np.int64),
                         -np.ones(N, dtype=np.int64), -np.ones(N, dtype=np.int64), np.zeros(1), np.zeros(1),
                         np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros(1), np.zeros(1),
                         np.full(1, nc, dtype=np.int64))


def _g0_cs(phi: float) -> float:
    return (1.0 - 0.5 * phi) / (1.0 - phi) ** 3


def mean_free_path(phi: float) -> float:
    """Enskog mean free path ``1 / (sqrt(2) n pi (2a)^2 g0_CS) = a / (3 sqrt(2) phi g0_CS)``. [a]"""
    return 1.0 / (3.0 * math.sqrt(2.0) * phi * _g0_cs(phi))


def default_shell_width(phi: float) -> float:
    """The engine's own shell width: the mean free path clipped to ``[SHELL_MIN, SHELL_MAX]``. [a]"""
    return min(max(mean_free_path(phi), SHELL_MIN), SHELL_MAX)


def strain_horizon(phi: float, gamma: float) -> float:
    """Strain ``s_max`` between global rebuilds: ``S_MAX`` at ``phi >= DENSE_PHI``, else
    ``S_MAX_DILUTE``; ``inf`` without shear. [-]"""
    if not gamma > 0:
        return math.inf
    return S_MAX if phi >= DENSE_PHI else max(S_MAX, S_MAX_DILUTE)


def fitted_horizon(s_max: float, step_strain: float | None) -> float:
    """The strain horizon ``s_max`` rounded down to a whole number ``k >= 1`` of steps of strain
    ``step_strain = gamma dt`` (times ``1 + HORIZON_MARGIN``); unchanged when it is shorter than
    one step, infinite, or ``step_strain`` is ``None``. [-]

    The engine rebuilds at a step start once less than half a horizon is left
    (:func:`sheardiff.sim.engine.run_steps`), so a horizon of ``k`` to ``k + 1`` steps rebuilds
    every ``k`` steps whatever its length: the rounding keeps every rebuild and shrinks the list
    radius ``R`` (fewer neighbours). The margin keeps a horizon of exactly ``k`` steps (St 1: 0.2 =
    8 x 0.025) from ending one roundoff before a step's end, which rebuilt it after ``k - 1``
    steps now and then (so those trajectories changed with the margin; the physics did not).
    """
    if step_strain is None or not (step_strain > 0 and math.isfinite(s_max)) or s_max < step_strain:
        return s_max
    k = math.floor(s_max / step_strain * (1.0 + 1e-12))  # (a ratio of 8 - 1e-15 is 8 steps)
    return k * step_strain * (1.0 + HORIZON_MARGIN)


def shell_geometry(L: float, phi: float, gamma: float, delta: float | None = None,
                   step_strain: float | None = None) -> ShellGeometry:
    """Choose ``delta_shell``, ``s_max`` and ``R`` for a box ``L`` at volume fraction ``phi``. [a, -]

    ``delta`` : the shell width chosen by the caller (a run's ``SimParams.shell_width``, whose
    rule is :func:`sheardiff.settings.shell_width`), in :data:`SHELL_WIDTH_RANGE`; ``None``: the
    engine's own choice below. Any width gives the same collisions (the list stays complete);
    it only trades shell events against neighbours.

    ``step_strain`` : strain of one time step ``gamma dt`` [-]; given, the horizon is fitted to
    whole steps (:func:`fitted_horizon`), which shrinks ``R`` (or keeps it, to the margin, where
    the horizon is a whole number of steps already).

    Without ``delta``, ``delta_shell`` is the Enskog mean free path ``1 / (sqrt(2) n pi (2a)^2 g0_CS) = a / (3 sqrt(2)
    phi g0_CS)`` clipped to ``[SHELL_MIN, SHELL_MAX]`` (a shell much thinner than the free path
    relists at every flight, a thicker one costs neighbours: ``phi R^3`` per particle), ``s_max =
    S_MAX`` in shear (``S_MAX_DILUTE`` below ``DENSE_PHI``). Measured (``benchmarks/engine_dt.py``, L = 48, dt = tau_p/10): at St 5,
    phi 0.15 and St 10, phi 0.30 the cost per collision is lowest for ``delta_shell`` 0.8-1 a and
    ``s_max`` 0.1-0.2 (0.08 where collisions are dense in strain, 0.2 where the rebuilds weigh
    more); a longer horizon lets the shear term of ``e_i`` grow (more shell events) and needs a
    larger ``R``. When ``R`` would exceed ``L/3`` (fewer than three cells)
    ``R = L/3`` and the shell and horizon shrink in proportion.
    """
    if delta is None:
        delta = default_shell_width(phi)
    else:
        lo, hi = SHELL_WIDTH_RANGE
        if not lo <= delta <= hi:
            raise ValueError(f"shell width must be in [{lo}, {hi}] a; got {delta}")
        delta = float(delta)
    s_max = fitted_horizon(strain_horizon(phi, gamma), step_strain)
    sig = float(sigma_min(s_max)) if gamma > 0 else 1.0
    R = (2.0 + 2.0 * delta) / sig
    R_cap = (L / 3.0) * (1.0 - 1e-6)
    if R > R_cap:
        # shrink the shell in proportion to the room R - 2a left, then the horizon to match
        delta *= (R_cap - 2.0) / (R - 2.0)
        R = R_cap
        if gamma > 0:
            sig = (2.0 + 2.0 * delta) / R
            s_max = (1.0 - sig * sig) / sig  # inverse of sigma_min
    if not delta > 0:
        raise ValueError(f"box L = {L} too small for a neighbour list (R = {R})")
    # reach and radius used for listing: with the roundoff margins of the module docstring
    reach = 2.0 + 2.0 * (delta * (1.0 + 1e-9) + 1e-12)
    R_list = float(horizon_radius(reach, s_max, gamma))
    nc = int(n_cells(L, R_list))  # (side >= R_list up to a relative roundoff of 1e-9, as in pair_rows)
    if nc < 3:
        raise ValueError(f"box L = {L} too small for three neighbour-list cells of side {R_list}")
    # the adaptive horizon's cap: S_MAX_ADAPTIVE, shortened until its cells fit three times
    s_cap = s_max
    if gamma > 0:
        s_cap = fitted_horizon(max(S_MAX_ADAPTIVE, s_max), step_strain)
        while s_cap > s_max and int(n_cells(L, horizon_radius(reach, s_cap, gamma))) < 3:
            s_cap = max(s_max, fitted_horizon(0.8 * s_cap, step_strain))
    return ShellGeometry(float(R_list), float(delta), float(s_max), int(nc), float(reach), float(s_cap))


def most_cells(L: float, reach: float) -> int:
    """Cells per side of the shortest horizon (``R = reach``; :func:`.cells.n_cells`): the room a
    list's ``head`` needs. [-]"""
    return int(n_cells(L, reach))


@njit(inline="always", **JIT_FLAGS)
def list_strain_of(horizon, gamma):
    """End of the criterion's strain window for a list of strain horizon ``horizon``: the horizon
    with the roundoff margin of the module docstring, 0 without shear. [-]"""
    return horizon * (1.0 + 1e-9) if gamma > 0.0 else 0.0


@njit(inline="always", **JIT_FLAGS)
def list_lifetime(horizon, gamma):
    """Time from a list's build to its end: the strain horizon over the shear rate, or without
    shear the refresh time itself (:func:`choose_horizon`). [time]"""
    return horizon / gamma if gamma > 0.0 else horizon


@njit(inline="always", **JIT_FLAGS)
def horizon_radius(reach, horizon, gamma):
    """Bound ``R = reach / sigma_min`` on a listed pair's frozen-frame separation (the cells'
    least side) for a list of strain horizon ``horizon``. [a]"""
    return reach / sigma_min(list_strain_of(horizon, gamma))


@njit(**JIT_FLAGS)
def choose_horizon(x, v, gamma, dt, delta_shell, excursion, s_fixed, s_cap):
    """Strain horizon of a list built now (:data:`HORIZON_EXCURSION`); without shear its refresh
    time. [-; time without shear]

    x, v : positions and velocities (N, 3), the peculiar velocity ``C = v - gamma x2 e1``. [a, a/time]
    gamma : shear rate. [1/time]; dt : time step. [time]
    delta_shell : shell width. [a]; excursion : ``u t_h / delta_shell`` (0: ``s_fixed``, and
        ``inf`` without shear). [-]
    s_fixed : the fixed horizon (:func:`shell_geometry`'s ``s_max``). [-]
    s_cap : the longest horizon (``s_cap``). [-]

    ``s = gamma t_h`` becomes the nearest whole number of steps of strain ``gamma dt`` (at least
    one), or below one step the nearest whole fraction ``gamma dt / k``, times ``1 +
    HORIZON_MARGIN``; at most ``s_cap``. Without shear nothing bounds a list's life, but the same
    economics hold (a rebuild re-lists a particle for a fifth of a shell event's cost): the list is
    refreshed after ``t_h`` itself, the nearest whole number of steps (at least one) times ``1 +
    HORIZON_MARGIN``, ``inf`` when nothing moves (:func:`list_lifetime`). A function of the state
    alone, so the trajectory does not depend on how the steps are split into calls.
    """
    shear = gamma > 0.0
    if excursion == 0.0:
        return s_fixed if shear else np.inf
    longest = s_cap if shear else np.inf
    N = x.shape[0]
    u2 = 0.0
    for i in range(N):
        c1 = v[i, 0] - gamma * x[i, 1]
        u2 += c1 * c1 + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2]
    if not u2 > 0.0:
        return longest
    t = excursion * delta_shell / math.sqrt(u2 / N)  # t_h
    if not t < 1e9 * dt:
        return longest  # (nearly at rest)
    if t >= dt or not shear:
        k = math.floor(t / dt + 0.5)
        t = (k if k > 1 else 1) * dt
    else:
        t = dt / math.floor(dt / t + 0.5)
    t *= 1.0 + HORIZON_MARGIN
    if not shear:
        return t
    s = gamma * t
    return s if s < s_cap else s_cap


# ---------------------------------------------------------------- excursion and shell time
@njit(inline="always", **JIT_FLAGS)
def excursion_of(x2, v1, v2, v3, P1, P2, P3, R1, R2, R3, q, gamma):
    """``(e, w)`` of one particle from its position ``x2`` [a], velocity ``v`` [a/time], peculiar
    displacement ``P`` [a], reference ``R = pref`` [a] and excursion integral ``q`` [a time]:
    excursion and its free-flight rate (scalars in and out; see :func:`.box.wrap_point` on
    helpers that take the arrays). [a, a/time]"""
    dp2 = P2 - R2
    e1 = P1 - R1 + gamma * q
    e3 = P3 - R3
    w1 = v1 - gamma * x2 + gamma * dp2
    return e1, dp2, e3, w1, v2, v3


@njit(inline="always", **JIT_FLAGS)
def excursion(x, v, disp, pref, q, i, gamma):
    """``(e_i, w_i)`` of particle ``i`` at its local time: excursion and its free-flight rate
    (:func:`excursion_of` on the rows of the arrays). [a, a/time]"""
    return excursion_of(x[i, 1], v[i, 0], v[i, 1], v[i, 2], disp[i, 0], disp[i, 1], disp[i, 2],
                        pref[i, 0], pref[i, 1], pref[i, 2], q[i], gamma)


@njit(inline="always", **JIT_FLAGS)
def shell_root(e1, e2, e3, w1, w2, w3, delta_shell):
    """Time until ``|e + w tau| = delta_shell`` from the excursion ``e`` and its rate ``w``;
    ``inf`` if never, 0 when already on or outside the shell (roundoff). [time]

    Stable root of ``w^2 tau^2 + 2 (e.w) tau + e^2 - delta^2 = 0``.
    """
    c = e1 * e1 + e2 * e2 + e3 * e3 - delta_shell * delta_shell
    if c >= 0.0:
        return 0.0
    a = w1 * w1 + w2 * w2 + w3 * w3
    if a == 0.0:
        return np.inf
    b = e1 * w1 + e2 * w2 + e3 * w3
    sq = math.sqrt(b * b - a * c)
    if b > 0.0:
        return -c / (b + sq)
    return (sq - b) / a


@njit(inline="always", **JIT_FLAGS)
def shell_time(x, v, disp, pref, q, i, gamma, delta_shell):
    """Time from particle ``i``'s local time until ``|e_i| = delta_shell`` in free flight (:func:`shell_root`). [time]"""
    e1, e2, e3, w1, w2, w3 = excursion(x, v, disp, pref, q, i, gamma)
    return shell_root(e1, e2, e3, w1, w2, w3, delta_shell)


# ---------------------------------------------------------------- frozen-frame cells
@njit(inline="always", **JIT_FLAGS)
def frozen_point(x1, x2, x3, s, delta_b, L):
    """``S(s)^-1 x`` wrapped into the frozen box (image vectors ``(delta_b, L, 0)``, ``L e1``, ``L e3``). [a]"""
    y1 = x1 - s * x2
    y2 = x2
    y3 = x3
    k2 = math.floor(y2 / L)
    y2 -= k2 * L
    y1 -= k2 * delta_b
    y1 -= math.floor(y1 / L) * L
    y3 -= math.floor(y3 / L) * L
    return y1, y2, y3


@njit(inline="always", **JIT_FLAGS)
def _cell_index(y1, y2, y3, w, nc):
    return (_bin(y1, w, nc) * nc + _bin(y2, w, nc)) * nc + _bin(y3, w, nc)


# The helpers below take the record's arrays, not the record: every use of a record field in
# compiled code is a reference-count update (an atomic), which in a hot loop costs more than
# the loop's arithmetic. Records are unpacked once per call of relist/rebuild.
@njit(inline="always", **JIT_FLAGS)
def _cell_move(head, nxt, prv, cell_of, i, c):
    """Move particle ``i`` out of its cell's doubly linked list into the head of cell ``c``."""
    c_old = cell_of[i]
    a = prv[i]
    b = nxt[i]
    if a >= 0:
        nxt[a] = b
    else:
        head[c_old] = b
    if b >= 0:
        prv[b] = a
    h = head[c]
    nxt[i] = h
    prv[i] = -1
    if h >= 0:
        prv[h] = i
    head[c] = i
    cell_of[i] = c


@njit(inline="always", **JIT_FLAGS)
def _gap2(d, lo, hi):
    """Squared distance from a point to the neighbouring cell on side ``d`` (-1, 0, +1) of its own,
    ``lo``/``hi`` its distances to the own cell's lower/upper faces. [a^2]"""
    if d < 0:
        return lo * lo
    if d > 0:
        return hi * hi
    return 0.0


@njit(inline="always", **JIT_FLAGS)
def _face_gaps(y, c, w, tol):
    """Distances of ``y`` to the lower and upper faces of its cell ``c`` (side ``w``), shortened by
    ``tol`` against roundoff and clamped at 0. [a]"""
    lo = y - c * w - tol
    hi = (c + 1) * w - y - tol
    return (lo if lo > 0.0 else 0.0), (hi if hi > 0.0 else 0.0)


@njit(inline="always", **JIT_FLAGS)
def neighbours_of(yhat, head, nxt, delta_b, i, L, R, nc, cand, reach, s_lo, s_hi):
    """Particles ``j != i`` whose ``d = Yhat_i - Yhat_j`` (frozen-frame minimum image, offset
    ``delta_b``) comes within ``reach`` under the shear for a strain in ``[s_lo, s_hi]``
    (:func:`.cells.swept_dist2`; every such ``|d| < R``), written to ``cand``; returns their number
    (``cand`` must hold N entries). [-]

    27-cell stencil over the cells ``head``/``nxt``; across the x2 boundary the x1 cells are
    centred on ``Yhat_i1 -+ delta_b``. A cell of the stencil farther than ``R`` from ``Yhat_i``
    (the sum of its squared face gaps, each shortened by ``1e-9 L`` against roundoff) holds no
    neighbour and is skipped (cells of side ``>= R``: about a third of them at ``R ~ L/nc``);
    the others are visited in the same order, so ``cand`` is the same list in the same order.
    Inlined: its callers are the hot path of a shell event.
    """
    w = L / nc
    tol = 1e-9 * L
    y1 = yhat[i, 0]
    y2 = yhat[i, 1]
    y3 = yhat[i, 2]
    cy = _bin(y2, w, nc)
    cz = _bin(y3, w, nc)
    y_lo, y_hi = _face_gaps(y2, cy, w, tol)
    z_lo, z_hi = _face_gaps(y3, cz, w, tol)
    R2 = R * R
    reach2 = reach * reach
    m = 0
    for dy in range(-1, 2):
        gy = _gap2(dy, y_lo, y_hi)
        if gy >= R2:
            continue
        ry = cy + dy
        u = y1
        if ry >= nc:
            ry -= nc
            u = y1 - delta_b
        elif ry < 0:
            ry += nc
            u = y1 + delta_b
        u -= math.floor(u / L) * L
        cx = _bin(u, w, nc)
        x_lo, x_hi = _face_gaps(u, cx, w, tol)
        for dx in range(-1, 2):
            gxy = gy + _gap2(dx, x_lo, x_hi)
            if gxy >= R2:
                continue
            rx = cx + dx
            if rx >= nc:
                rx -= nc
            elif rx < 0:
                rx += nc
            row = (rx * nc + ry) * nc
            for dz in range(-1, 2):
                if gxy + _gap2(dz, z_lo, z_hi) >= R2:
                    continue
                rz = cz + dz
                if rz >= nc:
                    rz -= nc
                elif rz < 0:
                    rz += nc
                j = head[row + rz]
                while j >= 0:
                    # branchless: j is written in the next slot, which is kept only for a neighbour
                    r1, r2, r3, k2 = min_image(y1 - yhat[j, 0], y2 - yhat[j, 1], y3 - yhat[j, 2], delta_b, L)
                    cand[m] = j
                    m += (swept_dist2(r1, r2, r3, s_lo, s_hi) < reach2) & (j != i)
                    j = nxt[j]
    return m


@njit(inline="always", **JIT_FLAGS)
def detach(nbr, nn, i):
    """Remove ``i`` from the rows of all its neighbours (order not kept) and empty its own row
    (the removal written into the loop: a helper per neighbour would pay reference counts)."""
    for k in range(nn[i]):
        j = nbr[i, k]
        n = nn[j]
        for kk in range(n):
            if nbr[j, kk] == i:
                nbr[j, kk] = nbr[j, n - 1]
                nn[j] = n - 1
                break
    nn[i] = 0


@njit(inline="always", **JIT_FLAGS)
def attach(nbr, nn, i, cand, m):
    """Enter the ``m`` neighbours ``cand[:m]`` of ``i`` (whose row is empty) in both rows.

    Returns ``LIST_OVERFLOW`` (and writes nothing) when a row would exceed the capacity.
    """
    cap = nbr.shape[1]
    if m > cap:
        return LIST_OVERFLOW
    for k in range(m):
        if nn[cand[k]] >= cap:
            return LIST_OVERFLOW
    for k in range(m):
        j = cand[k]
        nbr[i, k] = j
        nbr[j, nn[j]] = i
        nn[j] += 1
    nn[i] = m
    return LIST_OK


@njit(**JIT_FLAGS)
def grow(nl, need):
    """The same list with capacity ``max(need, 2 * capacity)`` (contents copied)."""
    N = nl.nbr.shape[0]
    cap = max(need, 2 * nl.nbr.shape[1])
    old = nl.nbr
    nn = nl.nn
    nbr = np.zeros((N, cap), dtype=np.int32)
    for i in range(N):
        for k in range(nn[i]):
            nbr[i, k] = old[i, k]
    return NeighbourList(nl.yhat, nl.pref, nl.q, nbr, nl.nn, nl.cell_of, nl.head, nl.nxt, nl.prv, nl.t_b,
                         nl.delta_b, nl.valid, nl.n_relist, nl.horizon, nl.radius, nl.n_cells)


@njit(inline="always", **JIT_FLAGS)
def relist_into(yhat, pref, q, nbr, nn, cell_of, head, nxt, prv, n_relist, delta_b, x, disp, i, s, L, R, nc,
                cand, reach, s_hi):
    """:func:`relist` on the record's arrays (the new pairs those that can touch at strains ``s ..
    s_hi``, :func:`neighbours_of`); returns the number ``m`` of new neighbours, or
    ``-(m + 1)`` when they do not fit the capacity: then ``i`` is detached and re-referenced, its
    neighbours are in ``cand[:m]``, and the caller grows the list and :func:`attach`-es them.

    Inlined into the drift: :func:`detach`, :func:`_cell_move`, :func:`neighbours_of` and
    :func:`attach`, one call each. A helper taking arrays pays their reference counts at every
    call (:func:`.box.wrap_point`), so the loops inside these steps call none (``detach`` once
    called a helper per neighbour: ~150 ns more per shell event, ``benchmarks/relist.py``)."""
    detach(nbr, nn, i)
    y1, y2, y3 = frozen_point(x[i, 0], x[i, 1], x[i, 2], s, delta_b, L)
    yhat[i, 0] = y1
    yhat[i, 1] = y2
    yhat[i, 2] = y3
    c = _cell_index(y1, y2, y3, L / nc, nc)
    if c != cell_of[i]:
        _cell_move(head, nxt, prv, cell_of, i, c)
    for d in range(3):
        pref[i, d] = disp[i, d]
    q[i] = 0.0
    n_relist[0] += 1
    m = neighbours_of(yhat, head, nxt, delta_b, i, L, R, nc, cand, reach, s if s < s_hi else s_hi, s_hi)
    if attach(nbr, nn, i, cand, m) == LIST_OVERFLOW:
        return -(m + 1)
    return m


@njit(**JIT_FLAGS)
def capacity_needed(nn, i, cand, m):
    """Row capacity that lets ``i`` and its ``m`` new neighbours ``cand[:m]`` take the pairs. [-]"""
    need = m
    for k in range(m):
        need = max(need, nn[cand[k]] + 1)
    return need


@njit(**JIT_FLAGS)
def relist(nl, x, disp, i, s, L, R, nc, cand, reach, s_hi):
    """Shell event of particle ``i`` at strain ``s`` since ``t_b`` (``x_i``, ``P_i`` at that instant).

    New reference point ``Yhat_i = S(s)^-1 x_i`` and ``e_i = 0``; ``i`` leaves its old neighbours'
    rows and enters those of its new neighbours (:func:`relist_into`: the pairs that can touch
    before the horizon ``s_hi``, within ``reach``). Returns the (possibly grown) list and the
    number of overflows that were handled by growing it.
    """
    m = relist_into(nl.yhat, nl.pref, nl.q, nl.nbr, nl.nn, nl.cell_of, nl.head, nl.nxt, nl.prv, nl.n_relist,
                    nl.delta_b[0], x, disp, i, s, L, R, nc, cand, reach, s_hi)
    n_over = 0
    if m < 0:
        m = -m - 1
        while attach(nl.nbr, nl.nn, i, cand, m) == LIST_OVERFLOW:
            nl = grow(nl, capacity_needed(nl.nn, i, cand, m))
            n_over += 1
    return nl, n_over


@njit(**JIT_FLAGS)
def rebuild(nl, x, disp, t_b, delta_b, L, R, nc, reach, s_hi):
    """Global rebuild at ``t_b`` (``x`` wrapped, strain 0): every ``Yhat_i = x_i``, ``e_i = 0``, all
    rows from the pairs that can touch at strains ``0 .. s_hi`` (swept distance below ``reach``,
    :func:`.cells.pair_rows` on cells of side ``>= R``, written into the rows directly), the cells
    refilled (``nc`` per side, at most the room of ``head``; the list records ``R`` and ``nc``).

    Returns the (possibly grown) list and the number of overflows handled by growing it.
    """
    N = x.shape[0]
    nl.t_b[0] = t_b
    nl.delta_b[0] = delta_b
    nl.radius[0] = R
    nl.n_cells[0] = nc
    yhat = nl.yhat
    pref = nl.pref
    q = nl.q
    nn = nl.nn
    head = nl.head
    nxt = nl.nxt
    prv = nl.prv
    cell_of = nl.cell_of
    head[:] = -1
    w = L / nc
    for i in range(N):
        x1 = x[i, 0]
        x2 = x[i, 1]
        x3 = x[i, 2]
        if 0.0 <= x1 < L and 0.0 <= x2 < L and 0.0 <= x3 < L:  # frozen_point at s = 0 returns x
            y1, y2, y3 = x1, x2, x3
        else:
            y1, y2, y3 = frozen_point(x1, x2, x3, 0.0, delta_b, L)
        yhat[i, 0] = y1
        yhat[i, 1] = y2
        yhat[i, 2] = y3
        for d in range(3):
            pref[i, d] = disp[i, d]
        q[i] = 0.0
        nn[i] = 0
    # the cell insertion written out (a helper taking the arrays costs ~30 ns per particle in reference
    # counts here); backwards, so that every cell lists its particles in index order
    for i in range(N - 1, -1, -1):
        c = _cell_index(yhat[i, 0], yhat[i, 1], yhat[i, 2], w, nc)
        h = head[c]
        nxt[i] = h
        prv[i] = -1
        if h >= 0:
            prv[h] = i
        head[c] = i
        cell_of[i] = c
    need = pair_rows(yhat, L, delta_b, R, nl.nbr, nn, reach, 0.0, s_hi)
    n_over = 0
    if need > nl.nbr.shape[1]:
        nn[:] = 0  # nothing to copy: the rows are filled again
        nl = grow(nl, need + need // 4 + 1)
        n_over = 1
        pair_rows(yhat, L, delta_b, R, nl.nbr, nn, reach, 0.0, s_hi)
    nl.valid[0] = 1
    nl.n_relist[0] = 0
    return nl, n_over


@njit(**JIT_FLAGS)
def sort_order(x, L, nc):
    """Permutation putting particles in cell order (cells of side ``L/nc``, x1 slowest), stable. [-]"""
    N = x.shape[0]
    w = L / nc
    cnt = np.zeros(nc * nc * nc + 1, dtype=np.int64)
    cell = np.empty(N, dtype=np.int64)
    for i in range(N):
        c = _cell_index(x[i, 0], x[i, 1], x[i, 2], w, nc)
        cell[i] = c
        cnt[c + 1] += 1
    for c in range(nc * nc * nc):
        cnt[c + 1] += cnt[c]
    order = np.empty(N, dtype=np.int64)
    for i in range(N):
        order[cnt[cell[i]]] = i
        cnt[cell[i]] += 1
    return order


def unlisted_contact_margin(x, disp, nl: NeighbourList, time: float, gamma: float, L: float, geom: ShellGeometry):
    """Brute-force check of the criterion (numpy, O(N^2); tests): returns
    ``(max_i |e_i| / delta_shell, min over unlisted pairs of |r_ij| - 2a, max identity error)``.

    ``|r_ij|`` is the true sheared minimum-image distance at ``time``; the identity error is
    ``max |r_ij - S(s)(Yhat_i - Yhat_j) - e_i + e_j|`` over the pairs closer than ``R``.
    """
    from sheardiff.sim.box import le_offset, min_image_array

    N = x.shape[0]
    s = gamma * (time - float(nl.t_b[0]))
    e = disp - nl.pref
    e[:, 0] += gamma * nl.q
    e_max = float(np.sqrt((e**2).sum(1)).max()) / geom.delta_shell
    iu, ju = np.triu_indices(N, 1)
    r, _ = min_image_array(x[iu] - x[ju], le_offset(gamma * time, L), L)
    dist = np.sqrt((r**2).sum(1))
    listed = np.zeros(len(iu), dtype=bool)
    pos = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(iu, ju))}
    for i in range(N):
        for j in nl.nbr[i, : nl.nn[i]]:
            a, b = (i, int(j)) if i < j else (int(j), i)
            listed[pos[(a, b)]] = True
    margin = float((dist[~listed] - 2.0).min()) if (~listed).any() else math.inf
    rho, _ = min_image_array(nl.yhat[iu] - nl.yhat[ju], float(nl.delta_b[0]), L)
    near = np.sqrt((rho**2).sum(1)) < float(nl.radius[0])
    Srho = rho.copy()
    Srho[:, 0] += s * rho[:, 1]
    pred = Srho + e[iu] - e[ju]
    err = float(np.abs(pred[near] - r[near]).max()) if near.any() else 0.0
    return e_max, margin, err
