"""State: the one object that flows through the engine (docs/architecture.md, "State").

Public fields (contract): ``x, v, disp, time, step, n_collisions, virial, energy_loss,
max_overlap, dt, n_rebuilds`` and :meth:`State.peculiar_velocity`; ``x, v, disp`` are always in
the original particle order. The remaining fields are the engine's book-keeping (neighbour
lists in the kernel's spatially sorted order and its permutation) and are not part of the
contract.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


@dataclass
class State:
    """Snapshot of a simulation.

    x : positions wrapped into ``[0, L)^3``, (N, 3). [a]
    v : lab-frame velocities consistent with the wrapped ``x``, (N, 3). [gamma a]
    disp : peculiar displacement ``P = int C dt`` since t = 0, (N, 3); P2, P3 are ordinary
        unwrapped displacements, P1 the displacement relative to the affine flow. [a]
    time : simulated time. [1/gamma]
    step : steps taken. [-]
    n_collisions : cumulative number of collisions. [-]
    virial : cumulative ``sum_coll r_AB,i dp_A,j`` (r_AB = x_A - x_B at contact, minimum
        image; dp_A the momentum change of A), (3, 3). [m a^2 gamma]
    energy_loss : cumulative kinetic energy lost in collisions. [m (gamma a)^2]
    max_overlap : largest ``2a - |r|`` ever seen (must stay below 1e-9). [a]
    dt : the integrator's time step, initialised from ``SimParams.dt``. [1/gamma]

    The box side and the shear rate are parameters (:class:`sheardiff.params.SimParams`), not
    state: :meth:`peculiar_velocity` takes the shear rate.
    """

    x: np.ndarray
    v: np.ndarray
    disp: np.ndarray
    time: float
    step: int
    n_collisions: int
    virial: np.ndarray
    energy_loss: float
    max_overlap: float
    dt: float
    # --- engine book-keeping (not part of the contract) ---
    n_rebuilds: int = 0
    n_shell: int = 0
    n_subdrifts: int = 0
    n_overflows: int = 0
    #: cumulative collisions of each particle, (N,) int64, original order (None before the first advance)
    collisions: np.ndarray = field(default=None, repr=False)
    #: time of each particle's latest collision (the TC model's clock), (N,) float, original order;
    #: ``-inf`` = none yet (None before the first advance) [1/gamma]
    last_collision: np.ndarray = field(default=None, repr=False)
    #: cumulative collisions of an inelastic run made elastic by the TC model [-]
    n_tc_elastic: int = 0
    #: cumulative encounters: collisions of a pair other than two particles whose latest
    #: collisions were with each other (``sheardiff.sim.collide.is_encounter``) [-]
    n_encounters: int = 0
    #: original index of each particle's latest collision partner, (N,) int64, original order;
    #: -1 = none yet (None before the first advance)
    last_partner: np.ndarray = field(default=None, repr=False)
    #: neighbour lists in the kernel's order (``sheardiff.sim.nlist.NeighbourList``) or None
    nlist: tuple = field(default=None, repr=False)
    #: the geometry ``nlist`` was built for (``sheardiff.sim.nlist.ShellGeometry``) or None
    list_geometry: tuple = field(default=None, repr=False)
    #: original particle index of each kernel row, (N,), or None (identity)
    perm: np.ndarray = field(default=None, repr=False)

    @property
    def N(self) -> int:
        """Number of particles. [-]"""
        return self.x.shape[0]

    def peculiar_velocity(self, shear_rate: float) -> np.ndarray:
        """``C = v - gamma x2 e1``, (N, 3). [gamma a]

        shear_rate : gamma of the run (``SimParams.shear_rate``). [1/time]
        """
        C = self.v.copy()
        C[:, 0] -= shear_rate * self.x[:, 1]
        return C

    def subset(self, idx) -> "State":
        """The particles ``idx`` (original indices, (M,)) as a state of their own: their
        per-particle arrays (copies, in the order of ``idx``), the same time, step and ``dt``,
        the cumulative counters and sums zeroed, and fresh book-keeping (the next :func:`advance
        <sheardiff.sim.engine.advance>` builds its lists). ``last_partner`` is renumbered into the
        subset; a partner outside it becomes -1, which the encounter test
        (:func:`sheardiff.sim.collide.is_encounter`) treats as it treated the absent particle: as
        neither of a pair inside the subset."""
        idx = np.asarray(idx, dtype=np.int64)

        def take(arr):
            return None if arr is None else arr[idx]  # (fancy indexing copies)

        last_partner = None
        if self.last_partner is not None:
            new_index = np.full(self.N, -1, dtype=np.int64)
            new_index[idx] = np.arange(idx.size)
            old = self.last_partner[idx]
            last_partner = np.where(old >= 0, new_index[np.maximum(old, 0)], -1)
        return State(x=take(self.x), v=take(self.v), disp=take(self.disp), time=self.time, step=self.step,
                     n_collisions=0, virial=np.zeros((3, 3)), energy_loss=0.0, max_overlap=0.0, dt=self.dt,
                     collisions=take(self.collisions), last_collision=take(self.last_collision),
                     last_partner=last_partner)

    def copy(self) -> "State":
        """Deep copy (arrays copied)."""
        kw = {}
        for name, val in self.__dict__.items():
            if isinstance(val, np.ndarray):
                val = val.copy()
            elif isinstance(val, tuple) and hasattr(val, "_fields"):  # a record of arrays
                val = type(val)(*(a.copy() if isinstance(a, np.ndarray) else a for a in val))
            kw[name] = val
        return replace(self, **kw)
