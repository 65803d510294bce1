"""What a sampler is: an observable of the averaging window that declares its outputs.

A sampler is fed one :class:`Frame` per sample interval and, at the end, returns its values by
name. Each value is declared once as an :class:`Output` (name, dims, units, long name, and the
summary key it fills, if any); :class:`sheardiff.result.Result` builds the summary, the netCDF
layout and the store catalog from these declarations, so a new observable touches one file.
Axes are fixed for the whole package: ``i, j`` = 1 flow, 2 gradient, 3 vorticity.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Output", "Coord", "Frame", "Frames", "batch_of", "Sampler", "COORDS"]


@dataclass(frozen=True)
class Coord:
    """A coordinate of the run's Dataset: name, units, long name."""

    name: str
    units: str
    long_name: str


#: Coordinates shared by the samplers (their values are set by the samplers' results).
COORDS = {c.name: c for c in (
    Coord("i", "1", "tensor index (1 flow, 2 gradient, 3 vorticity)"),
    Coord("j", "1", "tensor index (1 flow, 2 gradient, 3 vorticity)"),
    Coord("time", "1/gamma", "time of the averaging samples"),
    Coord("lag", "1/gamma", "lag of the mean-square displacement"),
    Coord("gk_lag", "1/gamma", "lag of the velocity correlations"),
    Coord("component", "1", "velocity component (1 flow, 2 gradient, 3 vorticity)"),
    Coord("velocity_bin", "gamma a", "centre of a peculiar-velocity bin"),
    Coord("transient_time", "1/gamma", "time of the transient record"),
    Coord("x2_bin", "a", "centre of a gradient-direction (x2) bin of the box [0, L)"),
)}


@dataclass(frozen=True)
class Output:
    """One declared result of a sampler.

    name : variable name in the Dataset (a scalar, ``dims = ()``, is a Dataset attribute).
    dims : dimension names (from :data:`COORDS`).
    units : units in the paper's scales (a = 1, m = 1, time 1/gamma).
    long_name : what it is, with the equation it comes from.
    summary : key in ``Result.summary()`` (``None``: not in the summary).
    """

    name: str
    dims: tuple
    units: str
    long_name: str
    summary: str | None = None


@dataclass
class Frame:
    """What a sampler sees at one sample: the run state, the peculiar velocity computed once.

    time : simulated time. [1/gamma]
    C : peculiar velocity ``v - gamma x2 e1``, (N, 3). [gamma a]
    disp : peculiar displacement ``P = int C dt``, (N, 3). [a]
    n_collisions : cumulative collisions. [-]
    virial : cumulative ``sum r_AB,i dp_A,j``, (3, 3). [m a^2 gamma]
    energy_loss : cumulative kinetic energy lost in collisions. [m (gamma a)^2]
    x : positions wrapped into ``[0, L)^3``, (N, 3) (``None`` where a caller has none). [a]
    shear_rate : gamma. [1/time]
    n_tc_elastic : cumulative collisions made elastic by the TC model. [-]
    n_encounters : cumulative encounters (collisions that are not repeats of a pair, see
        :func:`sheardiff.sim.collide.is_encounter`). [-]
    """

    time: float
    C: np.ndarray
    disp: np.ndarray
    n_collisions: int
    virial: np.ndarray
    energy_loss: float
    x: np.ndarray | None = None
    shear_rate: float = 1.0
    n_tc_elastic: int = 0
    n_encounters: int = 0


class Frames(list):
    """Consecutive :class:`Frame` objects of one batch (a list), with the per-particle arrays
    that the run computed for all of them at once, so that a vectorised sampler does not stack
    them again (:func:`batch_of`).

    C : peculiar velocities of every frame, (n, N, 3); ``frames[k].C`` is ``C[k]``. [gamma a]
    x2 : gradient coordinates of every frame, (n, N) (``None``: frames without positions). [a]
    """

    def __init__(self, frames, C: np.ndarray, x2: np.ndarray | None = None):
        super().__init__(frames)
        self.C = C
        self.x2 = x2


def batch_of(frames, name: str) -> np.ndarray:
    """The stacked ``"C"`` (n, N, 3) or ``"x2"`` (n, N) of consecutive ``frames``: a
    :class:`Frames`' own array, else stacked from the frames (any sequence of :class:`Frame`)."""
    arr = getattr(frames, name, None)
    if arr is not None:
        return arr
    if name == "C":
        return np.stack([np.asarray(f.C, dtype=np.float64) for f in frames])
    if name == "x2":
        if any(f.x is None for f in frames):
            raise ValueError("this sampler needs the positions (Frame.x); these frames have none")
        return np.stack([np.asarray(f.x)[:, 1] for f in frames])
    raise KeyError(name)


class Sampler:
    """Base class: ``start(frame, ctx)``, ``sample(frame)``, ``ready(ctx)``, ``finish(frame, ctx, results)``.

    ``ctx`` is the run's :class:`sheardiff.simulation.Context` (parameters, sample interval);
    ``results`` holds the values of the samplers finished before this one (declaration order),
    for observables that combine others (the pressure needs the kinetic stress).
    """

    #: Declared outputs, in summary order.
    outputs: tuple = ()

    def start(self, frame: Frame, ctx) -> None:
        """First sample of the averaging window."""
        self.sample(frame)

    def sample(self, frame: Frame) -> None:
        """One sample (every sample interval)."""

    def sample_batch(self, frames) -> None:
        """Consecutive samples, in order (default: :meth:`sample` on each; a sampler may do it in
        one vectorised pass, with the same result, on the stacked arrays of :func:`batch_of`)."""
        for frame in frames:
            self.sample(frame)

    def ready(self, ctx) -> bool:
        """True when this observable has what it needs to stop the averaging (default: always)."""
        return True

    def finish(self, frame: Frame, ctx, results: dict) -> dict:
        """Values of the declared outputs by name, and the coordinates they use."""
        raise NotImplementedError
