"""``sheardiff.simulate(...) -> Result``: one run from keyword inputs.

The inputs are normalised into a :class:`~sheardiff.spec.RunSpec` (validated before any work; a
bad value raises :class:`~sheardiff.params.ParameterError` naming the parameter and its range),
and a :class:`~sheardiff.simulation.Simulation` runs it (see ``Simulation.run`` for the loop
order). With ``checkpoint=FILE`` the run saves itself to FILE every ``checkpoint_every`` wall
seconds and at the end of the transient; the same call after the process was killed resumes
from FILE and returns the same summary as an uninterrupted run (``resumed_from_time`` says where
it resumed); the file is removed once the run has completed. With ``trajectory=FILE.gsd`` the
frames of the averaging window (``trajectory_transient=True``: the transient too) are written
every ``trajectory_every`` of simulated time to a GSD file (:mod:`sheardiff.trajectory`); a
resumed run keeps the frames written up to its checkpoint and continues the same file.
"""
from __future__ import annotations

import os

from .result import Result
from .simulation import CHECKPOINT_EVERY_S, Simulation
from .spec import RunSpec

__all__ = ["simulate"]


def simulate(*, progress: bool = False, checkpoint=None, checkpoint_every: float = CHECKPOINT_EVERY_S,
             trajectory=None, trajectory_every: float = 1.0, trajectory_transient: bool = False,
             R_diss: float = 1.0, analysis_thread: bool | None = None, **inputs) -> Result:
    """Run one discrete particle simulation and return its :class:`~sheardiff.result.Result`.

    Physics (:class:`~sheardiff.params.SimParams`):

    St : Stokes number ``tau_p gamma`` in ``(0, inf]``; or give ``tau_p``. [-]
    phi : solid volume fraction in ``(0, 0.45]``. [-]
    e : restitution coefficient in ``(0, 1]`` (default 1). [-]
    L : box side (default 48, the paper's). [a]
    shear_rate : gamma ``>= 0`` (default 1). [1/time]
    T0 : initial granular temperature (default 0). [(gamma a)^2]
    seed : RNG seed (default 0). [-]
    collisions_per_particle : collisions each particle has during the averaging (default 600). [-]
    dt_rule : ``"accuracy"`` (default: ``dt = tau_p/40``) or ``"paper"`` (``min(tau_p, tau_c)/50``). [-]
    dt : the time step instead of a rule. [1/gamma]
    integrator : ``"split"`` (default: kick-drift-kick, straight flights between half kicks) or
        ``"exact"`` (exact flights under drag in the shear between events; dt only paces the
        samples). At St = 1 the exact flights show the chattering of pairs held together by the
        shear: more collisions per encounter, a shorter tau_c (docs/theory.md, "Exact flights"). [-]
    dt_factor : the paper rule's divisor (default 50). [-]
    tau_p : particle relaxation time in ``(0, inf]`` instead of ``St``. [1/gamma]
    max_time : cap on the simulated time, transient included. [1/gamma]
    R_diss : hydrodynamic dissipation factor (Sangani et al. 1996): the drag rate is multiplied by
        it, ``tau_p -> tau_p / R_diss`` (the run's inputs hold the effective ``St``, ``tau_p``; the
        summary key ``R_diss`` the factor). Default 1 = Stokes drag alone. [-]

    Run control (:class:`~sheardiff.spec.RunControl`): ``transient_collisions``,
    ``transient_tau_p``, ``samples_per_tau``, ``max_collisions_factor``, ``max_transient_factor``,
    ``block_length``, ``n_groups``, ``velocity_bins``, ``freeze_factor``, ``max_tracked``.

    Options that do not change the result:

    progress : tqdm progress bar on stderr.
    checkpoint : checkpoint file (module docstring); ``None`` = none. [path]
    checkpoint_every : wall time between checkpoints. [s]
    trajectory : GSD file for the run's frames (:mod:`sheardiff.trajectory`); ``None`` = none. [path]
    trajectory_every : simulated time between two frames, > 0 (rounded to whole sample
        intervals). [1/gamma]
    trajectory_transient : also write the transient's frames (default: the averaging window
        only). [-]
    analysis_thread : the samplers take their samples in a second thread while the engine
        computes the next ones (the result is the same to the bit); ``None`` (default) = where
        this process may use more than one core. A sweep's workers run with ``False``. [-]
    """
    from .params import with_dissipation_factor

    spec = RunSpec.from_inputs(with_dissipation_factor(inputs, R_diss))
    writer = None
    if trajectory is not None:
        from .trajectory import Trajectory

        writer = Trajectory(trajectory, every=trajectory_every, transient=trajectory_transient)
    sim = None
    if checkpoint is not None and os.path.exists(checkpoint):
        sim = Simulation.load(checkpoint, spec)
    if sim is None:
        sim = Simulation(spec)
    result = sim.run(progress=progress, checkpoint=checkpoint, checkpoint_every=checkpoint_every,
                     trajectory=writer, analysis_thread=analysis_thread)
    if checkpoint is not None and os.path.exists(checkpoint):
        os.remove(checkpoint)
    if R_diss != 1:
        result.summary_data["R_diss"] = float(R_diss)
    return result
