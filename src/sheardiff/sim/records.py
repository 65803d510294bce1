"""Named records passed to the engine kernel (numba-compatible ``NamedTuple`` of arrays/scalars).

Only :func:`sheardiff.sim.engine.advance` builds them and calls the kernel; the neighbour-list
record lives in :mod:`.nlist`. Scalars that the kernel updates are one-element arrays (a
``NamedTuple`` is immutable, its arrays are not).
"""
from __future__ import annotations

import enum
from typing import NamedTuple

import numpy as np


class EngineFlag(enum.IntFlag):
    """Kernel status (bit mask); ``OK`` = success."""

    OK = 0
    OVERLAP = 2  # an overlap above collide.OVERLAP_TOL was seen
    RUNAWAY = 4  # more than MAX_EVENTS_PER_PARTICLE * N events in one drift


FLAG_OVERLAP = int(EngineFlag.OVERLAP)
FLAG_RUNAWAY = int(EngineFlag.RUNAWAY)


class Particles(NamedTuple):
    """Particle arrays in the kernel's (spatially sorted) order.

    x : positions, wrapped between steps, unwrapped inside a drift, (N, 3). [a]
    v : lab-frame velocities, (N, 3). [gamma a]
    disp : peculiar displacement ``P = int C dt``, (N, 3). [a]
    perm : original particle index of each row, (N,). [-]
    count : per-particle event counters (stale-event test of the calendar), (N,). [-]
    collisions : cumulative collisions of each particle, (N,). [-]
    tl : local time of ``x`` inside the current drift (0 outside), (N,). [1/gamma]
    last_collision : absolute time of each particle's latest collision (``-inf`` = none yet), the
        TC model's clock (:func:`.collide.tc_restitution`), (N,). [1/gamma]
    last_partner : original index of each particle's latest collision partner (-1 = none yet),
        the encounter test (:func:`.collide.is_encounter`), (N,). [-]
    """

    x: np.ndarray
    v: np.ndarray
    disp: np.ndarray
    perm: np.ndarray
    count: np.ndarray
    collisions: np.ndarray
    tl: np.ndarray
    last_collision: np.ndarray
    last_partner: np.ndarray


class KernelConfig(NamedTuple):
    """Constants of one kernel call.

    L : box side. [a]; gamma : shear rate. [1/time]; e : restitution. [-]
    tau_inv : ``1/tau_p`` (0 = no drag). [1/time]; decay_half : ``exp(-dt/(2 tau_p))``. [-]
    dt : time step. [time]
    radius, delta_shell, s_max, n_cells, reach, s_cap : neighbour-list geometry
        (:class:`.nlist.ShellGeometry`: the fixed horizon ``s_max`` and its cells, the cap
        ``s_cap`` of the adaptive one).
    horizon_excursion : adaptive strain horizon, ``u t_h / delta_shell`` at a step start
        (:func:`.nlist.choose_horizon`; 0 = the fixed ``s_max``). [-]
    max_events_per_particle : runaway guard, events per particle in one drift. [-]
    sort : spatially sort the particles at every global rebuild. [-]
    tc_time : TC model's contact duration: a collision of a pair one of whose particles collided
        less than ``tc_time`` before is elastic (0 = off; :func:`.collide.tc_restitution`). [time]
    exact_drag : the particles fly on the exact solutions under drag in shear between events
        (:mod:`.flight`; no kicks, ``decay_half = 1``) instead of straight lines between half kicks. [-]
    """

    L: float
    gamma: float
    e: float
    tau_inv: float
    decay_half: float
    dt: float
    radius: float
    delta_shell: float
    s_max: float
    n_cells: int
    reach: float
    s_cap: float
    horizon_excursion: float
    max_events_per_particle: int
    sort: bool
    tc_time: float
    exact_drag: bool


class Accumulators(NamedTuple):
    """Running totals of a run (updated in place by the kernel).

    virial : ``sum_coll r_AB,i dp_A,j``, (3, 3). [m a^2 gamma]
    energy_loss : collisional kinetic-energy loss, (1,). [m (gamma a)^2]
    max_overlap : largest ``2a - |r|`` seen, (1,). [a]
    n_collisions, n_rebuilds, n_shell, n_subdrifts, n_overflows : counters, (1,) each: collisions,
        global list rebuilds, shell events, drifts cut short (strain horizon), neighbour-capacity
        overflows handled by growing the list. [-]
    n_tc_elastic : collisions of an inelastic run (``e < 1``) made elastic by the TC model, (1,). [-]
    n_encounters : collisions that are encounters (:func:`.collide.is_encounter`), (1,). [-]
    """

    virial: np.ndarray
    energy_loss: np.ndarray
    max_overlap: np.ndarray
    n_collisions: np.ndarray
    n_rebuilds: np.ndarray
    n_shell: np.ndarray
    n_subdrifts: np.ndarray
    n_overflows: np.ndarray
    n_tc_elastic: np.ndarray
    n_encounters: np.ndarray


class EventLog(NamedTuple):
    """Optional collision log (capacity 0 = off): absolute times, original indices, count.

    t : (capacity,). [1/gamma]; ij : (capacity, 2). [-]; n : entries written, (1,). [-]
    """

    t: np.ndarray
    ij: np.ndarray
    n: np.ndarray


class Snapshots(NamedTuple):
    """Samples the kernel writes at step boundaries (``every`` = 0 or capacity 0: none), in the
    original particle order, so that one kernel call can serve many sample intervals.

    every : steps between two snapshots (a snapshot after steps every, 2 every, ...). [-]
    x : wrapped positions, (K, N, 3). [a]; v : lab-frame velocities, (K, N, 3). [gamma a]
    disp : peculiar displacement, (K, N, 3). [a]
    collisions : cumulative collisions of each particle, (K, N). [-]
    n_collisions : cumulative collisions, (K,). [-]
    virial : cumulative ``sum r_AB,i dp_A,j``, (K, 3, 3). [m a^2 gamma]
    energy_loss : cumulative collisional energy loss, (K,). [m (gamma a)^2]
    n_tc_elastic : cumulative collisions made elastic by the TC model, (K,). [-]
    n_encounters : cumulative encounters, (K,). [-]
    n : snapshots written, (1,). [-]
    """

    every: int
    x: np.ndarray
    v: np.ndarray
    disp: np.ndarray
    collisions: np.ndarray
    n_collisions: np.ndarray
    virial: np.ndarray
    energy_loss: np.ndarray
    n_tc_elastic: np.ndarray
    n_encounters: np.ndarray
    n: np.ndarray


#: Bytes of one particle in one snapshot (x, v, disp, collisions). [B]
SNAPSHOT_BYTES_PER_PARTICLE = 80


def new_snapshots(capacity: int, N: int, every: int) -> Snapshots:
    """Empty snapshot buffers for ``capacity`` samples of ``N`` particles, one every ``every`` steps."""
    K = int(capacity)
    return Snapshots(int(every) if K > 0 else 0, np.empty((K, N, 3)), np.empty((K, N, 3)), np.empty((K, N, 3)),
                     np.empty((K, N), dtype=np.int64), np.zeros(K, dtype=np.int64), np.zeros((K, 3, 3)), np.zeros(K),
                     np.zeros(K, dtype=np.int64), np.zeros(K, dtype=np.int64), np.zeros(1, dtype=np.int64))


def new_log(capacity: int) -> EventLog:
    return EventLog(np.zeros(capacity), np.zeros((capacity, 2), dtype=np.int64), np.zeros(1, dtype=np.int64))
