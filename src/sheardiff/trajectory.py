"""Trajectory: frames of a run written to a GSD file (HOOMD's schema), for OVITO, HOOMD and freud.

Units are the package's (a = 1, m = 1, time 1/gamma; axes 1 flow, 2 gradient, 3 vorticity).

What a frame holds (``gsd.hoomd.Frame``):

- ``configuration.box = [L, L, L, xy, 0, 0]``: the Lees-Edwards box as a triclinic box whose tilt
  ``xy = delta(t)/L`` is the current image offset ``delta = gamma L t mod L`` over L (HOOMD: the
  image at +L in x2 is displaced by ``xy L`` in x1, as in :mod:`sheardiff.sim.box`), so OVITO
  draws the sheared images; ``configuration.step`` = the engine's step;
- ``particles.position``: HOOMD's centred convention, ``r = x - (L/2)(1, 1, 1)`` wrapped into the
  triclinic cell (fractional coordinates in ``[-1/2, 1/2)``). [a]
- ``particles.image``: integer image flags with ``r + ix a1 + iy a2 + iz a3`` the unwrapped
  position (``a1 = L e1, a2 = (xy L, L, 0), a3 = L e3``). ``iy, iz`` are exact (from the
  peculiar displacement, ordinary in x2 and x3); ``ix`` follows the lab-frame x1, integrated as
  ``dX1 = dP1 + gamma (X2 + L/2) dt`` (trapezoid between two samples of the run, each sample
  interval; the rounding to an integer absorbs the quadrature error, exact for all practical
  sample intervals). Unwrapped positions start at the first frame's ``r``;
- ``particles.velocity``: the lab-frame velocity ``v`` (the fluid velocity is
  ``gamma (r2 + L/2) e1``). [gamma a]
- ``particles.diameter = 2a``, one type ``"A"``;
- ``log``: ``sheardiff/time`` [1/gamma], ``sheardiff/strain`` (gamma t) [-],
  ``sheardiff/le_offset`` (delta) [a], ``sheardiff/averaging`` (0 transient, 1 averaging window),
  ``sheardiff/n_collisions`` (cumulative, whole box) [-] and the per-particle
  ``particles/sheardiff/peculiar_velocity`` C [gamma a],
  ``particles/sheardiff/peculiar_displacement`` P [a] and
  ``particles/sheardiff/collisions`` (cumulative collisions of each particle, ``State.collisions``,
  int32; its sum is ``2 n_collisions``).

When frames are written: every ``stride`` samples of the run, ``stride = max(1,
round(every / sample_interval))``; the run's steps are never changed by a trajectory, so the
frames are equally spaced by ``stride * sample_interval`` (close to ``every``; the exact time of
each frame is in its log). By default only the averaging window is written (its first frame is
the window's first sample); with ``transient=True`` the transient is written too (from t = 0,
at the transient's chunk interval), before the window's frames.
"""
from __future__ import annotations

import math
import os
import warnings

import numpy as np

from .params import ParameterError

__all__ = ["Trajectory", "WARN_BYTES", "bytes_per_frame"]

#: A trajectory expected to grow beyond this size is warned about before it is written. [bytes]
WARN_BYTES = 1 << 30


def bytes_per_frame(N: int) -> int:
    """Upper estimate of one frame's size: float32 position, velocity, C, P, int32 image,
    float32 diameter, int32 collisions (12*5 + 4 + 4 bytes a particle) plus the chunk index. [bytes]"""
    return 68 * int(N) + 1024


def _import_gsd():
    try:
        import gsd.hoomd
    except ImportError:  # pragma: no cover - gsd is in the test extra
        raise ParameterError("trajectory: writing GSD files needs the gsd package (pip install gsd)") from None
    return gsd.hoomd


class Trajectory:
    """Writer of a run's frames to a GSD file (module docstring).

    path : GSD file (overwritten). [path]
    every : simulated time between two frames (rounded to whole sample intervals), > 0. [1/gamma]
    transient : also write the transient (default: the averaging window only). [-]
    warn_bytes : warn when the file is expected to exceed this size. [bytes]
    """

    def __init__(self, path, every: float = 1.0, transient: bool = False, warn_bytes: int = WARN_BYTES):
        if isinstance(every, (bool, np.bool_)) or not isinstance(every, (int, float, np.integer, np.floating)):
            raise ParameterError(f"trajectory_every must be a number > 0 [1/gamma]; got {every!r}")
        every = float(every)
        if not (every > 0 and math.isfinite(every)):
            raise ParameterError(f"trajectory_every must be a finite number > 0 [1/gamma]; got {every}")
        path = os.path.abspath(os.fspath(path))
        parent = os.path.dirname(path)
        if not os.path.isdir(parent):
            raise ParameterError(f"trajectory: directory {parent!r} does not exist")
        if os.path.isdir(path):
            raise ParameterError(f"trajectory: {path!r} is a directory")
        _import_gsd()
        self.path = path
        self.every = every
        self.transient = bool(transient)
        self.warn_bytes = int(warn_bytes)
        self.n_frames = 0
        self.phase = None  # "transient" / "averaging" once begun
        self.stride = 1
        self.count = 0
        self.last_time = None
        self.X = None  # unwrapped positions in the HOOMD frame [a]
        self.P_prev = None
        self.t_prev = None
        self.warned = False
        self.with_counts = False
        self._file = None

    # ------------------------------------------------------------------ pickling (checkpoints)
    def __getstate__(self):
        d = dict(self.__dict__)
        d["_file"] = None  # the open file never enters a checkpoint
        return d

    # ------------------------------------------------------------------ file
    def _open(self):
        if self._file is None:
            hoomd = _import_gsd()
            self._file = hoomd.open(self.path, "a" if self.n_frames else "w")
        return self._file

    def reopen(self) -> None:
        """After a resume: keep the frames written up to the checkpoint, drop any later ones."""
        hoomd = _import_gsd()
        keep = self.n_frames
        frames = []
        if os.path.isfile(self.path):
            try:
                with hoomd.open(self.path, "r") as f:
                    frames = [f[i] for i in range(min(len(f), keep))]
            except Exception:  # noqa: BLE001 - a truncated file: start it again below
                frames = []
        if len(frames) < keep:
            warnings.warn(f"trajectory {self.path!r} lost {keep - len(frames)} frame(s) written before the "
                          "checkpoint; it continues from the resumed time", RuntimeWarning, stacklevel=3)
        tmp = self.path + ".tmp"
        with hoomd.open(tmp, "w") as f:
            for fr in frames:
                f.append(fr)
        os.replace(tmp, self.path)
        self.n_frames = len(frames)
        self._file = hoomd.open(self.path, "a")

    def flush(self) -> None:
        if self._file is not None:
            self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    # ------------------------------------------------------------------ geometry
    def box(self, state) -> tuple[float, float]:
        """``(L, xy)`` of the state's triclinic box, ``xy = delta/L`` (the run's ``L`` and
        ``shear_rate`` are given to :meth:`begin`). [a], [-]"""
        strain = self.shear_rate * float(state.time)
        return self.L, strain - math.floor(strain)

    def centred_positions(self, state) -> np.ndarray:
        """``x - L/2`` wrapped into the triclinic cell (fractional coordinates in [-1/2, 1/2)). [a]"""
        L, xy = self.box(state)
        r = np.asarray(state.x, dtype=np.float64) - 0.5 * L
        for d in (1, 2):
            r[:, d] -= np.floor(r[:, d] / L + 0.5) * L
        s1 = (r[:, 0] - xy * r[:, 1]) / L
        r[:, 0] -= np.floor(s1 + 0.5) * L
        return r

    def _update(self, state) -> None:
        """Advance the unwrapped positions to ``state`` (every sample of the run)."""
        P = np.asarray(state.disp, dtype=np.float64)
        t = float(state.time)
        if self.X is None:
            self.X = self.centred_positions(state)
        else:
            dP = P - self.P_prev
            X2_old = self.X[:, 1].copy()
            self.X += dP
            self.X[:, 0] += self.shear_rate * (t - self.t_prev) * (0.5 * (X2_old + self.X[:, 1]) + 0.5 * self.L)
        self.P_prev, self.t_prev = P.copy(), t

    def images(self, state, r) -> np.ndarray:
        """Image flags of the wrapped ``r`` against the unwrapped positions, (N, 3) int32. [-]"""
        L, xy = self.box(state)
        iy = np.rint((self.X[:, 1] - r[:, 1]) / L)
        iz = np.rint((self.X[:, 2] - r[:, 2]) / L)
        ix = np.rint((self.X[:, 0] - r[:, 0] - iy * xy * L) / L)
        return np.stack([ix, iy, iz], axis=1).astype(np.int32)

    # ------------------------------------------------------------------ frames
    def begin(self, state, params, interval: float, phase: str, expected_duration: float | None = None) -> None:
        """Start a phase (``"transient"`` or ``"averaging"``) whose samples are ``interval`` apart;
        writes its first frame. params : the run's :class:`~sheardiff.params.SimParams` (box side
        ``L`` [a], ``shear_rate`` [1/time]). expected_duration : the phase's expected length, for
        the size warning (``None``: unknown). [1/gamma]"""
        self.L, self.shear_rate = float(params.L), float(params.shear_rate)
        self.phase = phase
        self.interval = float(interval)
        self.stride = self.stride_for(self.interval)
        self.count = 0
        if expected_duration is not None and math.isfinite(expected_duration) and not self.warned:
            frames = self.n_frames + int(expected_duration / (self.stride * self.interval)) + 1
            size = frames * bytes_per_frame(state.N)
            if size > self.warn_bytes:
                self.warned = True
                warnings.warn(f"trajectory {self.path!r} is expected to reach about {size / 1e6:.0f} MB "
                              f"({frames} frames x {bytes_per_frame(state.N)} bytes), more than "
                              f"{self.warn_bytes / 1e6:.0f} MB; raise trajectory_every (now {self.every:g})",
                              RuntimeWarning, stacklevel=3)
        self._update(state)
        self._write(state)

    def stride_for(self, interval: float) -> int:
        """Samples between two frames for samples ``interval`` apart (about ``every``). [-]"""
        return max(1, int(round(self.every / interval))) if interval > 0 else 1

    def due(self) -> bool:
        """Count one sample of the current phase; True when it is the sample of a frame."""
        self.count += 1
        return self.count % self.stride == 0

    def step(self, state) -> None:
        """One sample of the current phase; writes a frame every ``stride`` samples."""
        if self.phase is None:
            return
        self._update(state)
        if self.due():
            self._write(state)

    @staticmethod
    def collision_counts(state):
        """Cumulative collisions of each particle (``State.collisions``), int32 (N,); zeros before
        the first engine call. [-]"""
        counts = getattr(state, "collisions", None)
        if counts is None:
            return np.zeros(state.N, dtype=np.int32)
        return np.asarray(counts, dtype=np.int32)

    def write(self, state) -> None:
        """Write ``state`` as a frame of the current phase now (a frame the run kept for later:
        the early averaging window's, :class:`sheardiff.simulation.Simulation`); a frame not
        later than the last one written is skipped."""
        self._update(state)
        self._write(state)

    def _write(self, state) -> None:
        t = float(state.time)
        if self.last_time is not None and t <= self.last_time:
            return
        hoomd = _import_gsd()
        L, xy = self.box(state)
        N = state.N
        r = self.centred_positions(state)
        fr = hoomd.Frame()
        fr.configuration.step = int(state.step)
        fr.configuration.box = [L, L, L, xy, 0.0, 0.0]
        fr.configuration.dimensions = 3
        fr.particles.N = N
        fr.particles.types = ["A"]
        fr.particles.typeid = np.zeros(N, dtype=np.uint32)
        fr.particles.position = r.astype(np.float32)
        fr.particles.image = self.images(state, r)
        fr.particles.velocity = np.asarray(state.v, dtype=np.float32)
        fr.particles.diameter = np.full(N, 2.0, dtype=np.float32)
        fr.log["sheardiff/time"] = np.array([t], dtype=np.float64)
        fr.log["sheardiff/strain"] = np.array([self.shear_rate * t], dtype=np.float64)
        fr.log["sheardiff/le_offset"] = np.array([xy * L], dtype=np.float64)
        fr.log["sheardiff/averaging"] = np.array([1 if self.phase == "averaging" else 0], dtype=np.uint8)
        fr.log["sheardiff/n_collisions"] = np.array([int(state.n_collisions)], dtype=np.int64)
        fr.log["particles/sheardiff/peculiar_velocity"] = np.asarray(state.peculiar_velocity(self.shear_rate), dtype=np.float32)
        fr.log["particles/sheardiff/peculiar_displacement"] = np.asarray(state.disp, dtype=np.float32)
        fr.log["particles/sheardiff/collisions"] = self.collision_counts(state)
        f = self._open()
        f.append(fr)
        f.flush()
        self.n_frames += 1
        self.last_time = t
        if not self.warned and self.n_frames * bytes_per_frame(N) > self.warn_bytes:
            self.warned = True
            warnings.warn(f"trajectory {self.path!r} has passed {self.warn_bytes / 1e6:.0f} MB; "
                          f"raise trajectory_every (now {self.every:g})", RuntimeWarning, stacklevel=3)
