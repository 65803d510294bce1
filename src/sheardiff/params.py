"""Input parameters of a simulation, validated early.

Units are the paper's (section II, dimensionless form): particle radius ``a = 1``, particle mass ``m = 1``,
time unit ``1/shear_rate`` when there is shear. Axes are fixed once for the whole package:
1 = flow, 2 = gradient, 3 = vorticity.

Every violation raises :class:`ParameterError` naming the parameter and its allowed range;
the CLI turns it into one line on stderr and exit status 2.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, field

#: Highest volume fraction the seeding routine is asked to reach. []
PHI_MAX = 0.45
#: Particle radius; the unit of length. [a]
RADIUS = 1.0
#: Smallest box: three neighbour-list cells of side 2a + this margin (the engine shrinks its
#: shells to fit, see ``sim.nlist.shell_geometry``). [a]
MIN_LIST_MARGIN = 0.6
#: Memory a particle needs in a run, engine and samplers together (upper estimate). [bytes]
BYTES_PER_PARTICLE = 1000


def available_memory() -> int:
    """Physical memory of this machine. [bytes]"""
    try:
        import psutil

        return int(psutil.virtual_memory().total)
    except Exception:  # pragma: no cover - psutil comes with dask.distributed
        import os

        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


class ParameterError(ValueError):
    """A parameter outside its allowed range (the message names both)."""


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise ParameterError(message)


def n_particles(phi: float, L: float) -> int:
    """``N = round(phi L^3 / (4 pi a^3 / 3))`` (paper section II: phi set by the number of particles in a fixed box). [-]"""
    return int(round(phi * L**3 / (4.0 * math.pi / 3.0)))


def realised_phi(N: int, L: float) -> float:
    """Volume fraction actually realised by ``N`` spheres of radius ``a`` in a box ``L^3``. [-]"""
    return N * (4.0 * math.pi / 3.0) / L**3


#: Default TC contact duration of an inelastic run (see :func:`default_tc_time`). [1/gamma]
TC_TIME_DEFAULT = 1e-4


def default_tc_time(e: float) -> float:
    """The TC model's default contact duration (docs/theory.md, "Inelastic collapse and the TC
    model"): 0 (off) for ``e = 1``, so elastic runs are the plain hard-sphere model bit for bit;
    :data:`TC_TIME_DEFAULT` for ``e < 1`` (the Hertz contact time of millimetre glass beads,
    about 1e-5 s, at a shear rate of 10 /s). [1/gamma]

    e : restitution coefficient. [-]
    """
    return 0.0 if e >= 1.0 else TC_TIME_DEFAULT


def with_dissipation_factor(inputs: dict, R_diss: float = 1.0) -> dict:
    """The inputs with the drag rate multiplied by ``R_diss``: ``tau_p -> tau_p / R_diss``
    (``St -> St / R_diss``), the hydrodynamic-interaction factor of Sangani, Mo, Tsao & Koch
    (J. Fluid Mech. 313, 309 (1996)) as the paper's section II suggests; ``R_diss = 1`` is Stokes
    drag alone (the paper's simulations).

    Parameters
    ----------
    inputs : keyword inputs of a run (``St`` or ``tau_p`` among them).
    R_diss : viscous-dissipation factor, a finite number > 0. [-]
    """
    _check(isinstance(R_diss, (int, float)) and math.isfinite(R_diss) and R_diss > 0,
           f"R_diss must be a finite number > 0; got {R_diss}")
    out = dict(inputs)
    if R_diss != 1:
        for name in ("St", "tau_p"):
            if out.get(name) is not None:
                out[name] = float(out[name]) / float(R_diss)
    return out


@dataclass(frozen=True)
class SimParams:
    """Everything that defines a run; a run is reproducible from ``(SimParams, build)``.

    Give either ``St`` or ``tau_p`` (``St = tau_p * shear_rate``); ``inf`` means no drag.

    Attributes
    ----------
    phi : requested solid volume fraction, ``0 < phi <= 0.45``. [-]
    St : Stokes number ``tau_p * shear_rate`` in ``(0, inf]``. [-]
    tau_p : particle relaxation time in ``(0, inf]``; alternative to ``St``. [1/gamma]
    e : normal restitution coefficient, ``0 < e <= 1``. [-]
    L : cubic box side. [a]
    shear_rate : gamma ``>= 0``; 0 = no shear (then give ``tau_p`` and ``T0 > 0``). [1/time]
    T0 : initial granular temperature; 0 = velocities equal the local fluid velocity; ``None`` =
        chosen by ``start`` (the field then holds the chosen value). [(gamma a)^2]
    start : how the run starts: ``"cold"`` (``T0 = 0``, the particles move with the fluid),
        ``"hot"`` (``T0`` at the ignited branch of the kinetic theory), ``"theory"`` (``T0`` at the
        theory's a-priori steady state, ignited or quenched; both rules in
        :func:`sheardiff.settings.initial_temperature`) or ``"given"`` (an explicit ``T0 > 0``);
        ``None`` = ``"cold"`` if ``T0`` is 0 or not given, else ``"given"``. A hot or theory start
        with ``T0 > 0`` keeps that ``T0`` (a summary's inputs fed back). [-]
    seed : RNG seed; same seed and build give a bit-identical run. [-]
    collisions_per_particle : collisions each particle experiences during averaging. [-]
    dt_factor : the paper rule's ``dt = min(tau_p, tau_c) / dt_factor`` (section II: 50). [-]
    dt_rule : how the time step is chosen when ``dt`` is not given: ``"accuracy"`` (default,
        ``tau_p / 40``) or ``"paper"`` (section II); see :mod:`sheardiff.settings`.
    dt : the time step; ``None`` = chosen by ``dt_rule`` (the field then holds the chosen value). [1/gamma]
    max_time : hard cap on simulated time, transient included; ``None`` = no cap. [1/gamma]
    tc_time : the TC model's contact duration (Luding & McNamara 1998): a collision of a pair
        one of whose particles collided less than ``tc_time`` before is elastic; ``0 <= tc_time
        < inf``, 0 = off; ``None`` = :func:`default_tc_time` (0 for ``e = 1``). [1/gamma]
    shell_width : width of the engine's neighbour-list shells, a numerical choice that leaves the
        collisions unchanged (it trades re-listings against neighbours); in ``[0.05, 4]``;
        ``None`` = chosen by :func:`sheardiff.settings.shell_width` from the a-priori ``T`` (the
        field then holds the chosen value). [a]
    integrator : how the drag acts between collisions: ``"split"`` (kick-drift-kick: straight
        flights between half kicks, second order in dt) or ``"exact"`` (every particle on its exact
        trajectory under drag in the shear flow between events, collisions at their exact times;
        dt then only paces sampling); see :mod:`sheardiff.sim.engine`. [-]
    """

    phi: float
    St: float | None = None
    tau_p: float | None = None
    e: float = 1.0
    L: float = 48.0
    shear_rate: float = 1.0
    T0: float | None = None
    start: str | None = None
    seed: int = 0
    collisions_per_particle: float = 600.0
    dt_factor: float = 50.0
    max_time: float | None = None
    dt_rule: str = "accuracy"
    dt: float | None = None
    tc_time: float | None = None
    shell_width: float | None = None
    integrator: str = "split"
    # derived, filled in __post_init__
    N: int = field(init=False)

    def __post_init__(self) -> None:
        _check(self.shear_rate is not None and math.isfinite(self.shear_rate) and self.shear_rate >= 0,
               f"shear_rate must be a finite number >= 0; got {self.shear_rate}")
        if self.St is not None and self.tau_p is not None:
            raise ParameterError("give either St or tau_p, not both")
        if self.St is None and self.tau_p is None:
            raise ParameterError("St (or tau_p) is required: St in (0, inf]")
        if self.St is not None:
            _check(self.St > 0 and not math.isnan(self.St), f"St must be in (0, inf]; got {self.St}")
            _check(self.shear_rate > 0, "St needs shear_rate > 0; with shear_rate = 0 give tau_p in (0, inf]")
            object.__setattr__(self, "tau_p", float(self.St) / self.shear_rate)
        else:
            _check(self.tau_p > 0 and not math.isnan(self.tau_p), f"tau_p must be in (0, inf]; got {self.tau_p}")
            object.__setattr__(self, "St", float(self.tau_p) * self.shear_rate if self.shear_rate > 0 else math.inf)
        _check(0.0 < self.phi <= PHI_MAX, f"phi must be in (0, {PHI_MAX}]; got {self.phi}")
        _check(0.0 < self.e <= 1.0, f"e must be in (0, 1]; got {self.e}")
        min_L = 3.0 * (2.0 * RADIUS + MIN_LIST_MARGIN)
        _check(math.isfinite(self.L) and self.L >= min_L - 1e-9,
               f"L must be >= {min_L:g} (three neighbour-list cells); got {self.L}")
        self._resolve_start()
        _check(self.T0 >= 0 and math.isfinite(self.T0), f"T0 must be a finite number >= 0; got {self.T0}")
        _check(self.shear_rate > 0 or self.T0 > 0, "with shear_rate = 0 the gas needs T0 > 0")
        _check(self.collisions_per_particle > 0,
               f"collisions_per_particle must be > 0; got {self.collisions_per_particle}")
        _check(self.dt_factor >= 1, f"dt_factor must be >= 1; got {self.dt_factor}")
        _check(self.max_time is None or self.max_time > 0, f"max_time must be > 0; got {self.max_time}")
        _check(int(self.seed) == self.seed and self.seed >= 0, f"seed must be an integer >= 0; got {self.seed}")
        N = n_particles(self.phi, self.L)
        _check(N >= 2, f"phi * L^3 too small: N = {N} particles; need N >= 2 (raise phi or L)")
        need, have = N * BYTES_PER_PARTICLE, available_memory()
        _check(need <= 0.8 * have, f"L = {self.L:g} at phi = {self.phi:g} means N = {N:.3g} particles, about "
               f"{need / 2**30:.3g} GiB; this machine has {have / 2**30:.3g} GiB (lower L)")
        object.__setattr__(self, "N", N)
        from sheardiff.settings import INTEGRATORS

        _check(self.integrator in INTEGRATORS,
               f"integrator must be one of {', '.join(INTEGRATORS)}; got {self.integrator!r}")
        if self.dt is None:
            from sheardiff.settings import time_step

            object.__setattr__(self, "dt", time_step(St=float(self.St), tau_p=float(self.tau_p), phi=self.phi,
                                                     e=self.e, shear_rate=self.shear_rate, T0=self.T0,
                                                     rule=self.dt_rule, dt_factor=self.dt_factor,
                                                     integrator=self.integrator))
        else:
            from sheardiff.settings import DT_RULES

            _check(self.dt_rule in DT_RULES, f"dt_rule must be one of {', '.join(DT_RULES)}; got {self.dt_rule!r}")
        _check(math.isfinite(self.dt) and self.dt > 0, f"dt must be a finite number > 0; got {self.dt}")
        if self.tc_time is None:
            object.__setattr__(self, "tc_time", default_tc_time(self.e))
        try:
            tc_time = float(self.tc_time)
        except (TypeError, ValueError):
            tc_time = math.nan
        _check(math.isfinite(tc_time) and tc_time >= 0,
               f"tc_time must be a finite number >= 0 [1/gamma] (0 = TC model off); got {self.tc_time!r}")
        object.__setattr__(self, "tc_time", tc_time)
        from sheardiff.sim.nlist import SHELL_WIDTH_RANGE

        if self.shell_width is None:
            from sheardiff.settings import shell_width

            object.__setattr__(self, "shell_width", shell_width(St=float(self.St), phi=self.phi, e=self.e,
                                                                shear_rate=self.shear_rate, T0=self.T0))
        lo, hi = SHELL_WIDTH_RANGE
        _check(isinstance(self.shell_width, numbers.Real) and lo <= self.shell_width <= hi,
               f"shell_width must be in [{lo:g}, {hi:g}] a; got {self.shell_width!r}")
        object.__setattr__(self, "shell_width", float(self.shell_width))

    def _resolve_start(self) -> None:
        """Fill ``start`` and ``T0`` (the rule turning ``"hot"`` into a ``T0`` is in ``settings``)."""
        from sheardiff.settings import START_RULES

        T0 = self.T0
        _check(T0 is None or (isinstance(T0, numbers.Real) and not isinstance(T0, bool) and T0 >= 0
                              and math.isfinite(T0)),
               f"T0 must be a finite number >= 0; got {T0}")
        start = self.start
        if start is None:
            start = "cold" if not T0 else "given"
        _check(start in START_RULES, f"start must be one of {', '.join(START_RULES)}; got {start!r}")
        if start == "cold":
            _check(not T0, f"start='cold' means T0 = 0; got T0 = {T0} (use start='given')")
            T0 = 0.0
        elif start == "given":
            _check(bool(T0), "start='given' needs T0 > 0")
        elif not T0:
            _check(self.shear_rate > 0 and math.isfinite(self.St),
                   f"start={start!r} needs shear (shear_rate > 0) and drag (St finite)")
            from sheardiff.settings import initial_temperature

            T0 = initial_temperature(start, St=float(self.St), phi=self.phi, e=self.e, shear_rate=self.shear_rate)
        object.__setattr__(self, "T0", float(T0))
        object.__setattr__(self, "start", start)

    @property
    def volume(self) -> float:
        """Box volume ``L^3``. [a^3]"""
        return self.L**3

    @property
    def number_density(self) -> float:
        """``n = N / L^3``. [1/a^3]"""
        return self.N / self.L**3

    @property
    def phi_realised(self) -> float:
        """Volume fraction of the ``N`` particles actually placed. [-]"""
        return realised_phi(self.N, self.L)

    def inputs(self) -> dict:
        """Every input parameter as a JSON-friendly dict (``inf`` kept as a float)."""
        d = asdict(self)
        d.pop("N")
        return d
