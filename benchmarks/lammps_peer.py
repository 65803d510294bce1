#!/usr/bin/env python
"""Peer benchmark: LAMMPS (stiff soft spheres) against the sheardiff hard-sphere engine.

Same physics on both sides (paper section II): spheres of radius ``a = 1`` and mass 1 in a
Lees-Edwards triperiodic cube of side ``L``, simple shear ``u = gamma x2 e1`` (gamma = 1),
Stokes drag ``dv/dt = (u(x) - v)/tau_p`` with ``tau_p = St/gamma``, elastic (e = 1) smooth
collisions. LAMMPS approximates the hard-sphere collision by a stiff repulsive harmonic contact
(``pair_style harmonic/cut``: force ``K (2a - r)`` while ``r < 2a``, no damping, so e = 1 in
continuous time) resolved with ``steps_per_contact`` steps per contact duration
``t_c = pi sqrt(m_eff/K)`` (``m_eff = 1/2``).

LAMMPS setup and why it is the same physics
-------------------------------------------
* ``region prism 0 L 0 L 0 L 0 0 0`` + ``fix deform 1 xy erate gamma remap v flip yes``: the
  tilt grows at ``gamma L`` per unit time, i.e. the image at ``x2 + L`` is displaced by the
  Lees-Edwards offset ``delta(t) = gamma L t`` (mod the flip, see below). ``remap v`` changes
  ``v1`` by ``-/+ gamma L`` when an atom crosses ``x2 = L`` / ``x2 = 0`` -- exactly the paper's rule (section II).
  Positions are not remapped affinely (that would be ``remap x``): atoms carry the streaming
  velocity in ``v``. The flip (tilt ``> L/2`` -> ``-L/2``) only relabels the same lattice of
  periodic images, so it changes nothing physical; it costs a re-neighbouring.
* Drag on the PECULIAR velocity: ``fix langevin 0 0 tau_p seed`` with
  ``fix_modify temp`` a ``compute temp/deform``. With a bias compute, fix langevin removes the
  streaming velocity ``gamma (x2 - x2lo) e1`` (from the box deformation rate) before computing
  the drag ``-m C / tau_p`` and restores it afterwards; at target temperature 0 the random force
  is exactly zero. So ``dv/dt = -(v - gamma x2 e1)/tau_p`` as in ``sim/drag.py``. (``fix viscous`` would
  drag the lab-frame velocity toward 0: wrong physics. ``fix nvt/sllod`` adds a Nose-Hoover
  thermostat instead of linear drag: also not this problem.) The script checks it: a few
  non-colliding atoms are propagated by LAMMPS and compared with the exact drag propagator of
  ``sim.drag.propagate_exact``.
* ``fix nve``: velocity Verlet. The drag is evaluated with the half-step velocity, an
  O(dt/tau_p) ~ 1e-5 error.

Differences from the hard-sphere model: finite contact time ``t_c`` and overlap (measured, kept
~1e-2 a at the fastest impacts), contacts are not instantaneous (three-body contacts can
overlap in time), the drag also acts during a contact (negligible, t_c/tau_p ~ 1e-4).

Measured: LAMMPS wall (and process CPU) seconds per unit strain, atom-steps/s, steady
granular temperature ``T = <C.C>/3``, kinetic stress ``T_ij``, collision frequency
(``<pairs in contact> / t_c`` per pair, from snapshots), max overlap (snapshots every
``sample_every`` steps), collisional stress from the virial, and the shear energy balance
residual ``(-gamma (n T12 + P12^c) - 3 n T/tau_p) / (3 n T/tau_p)``.
Protocol (steady state): the engine first runs from its initial state past the transient
(``--warm-strain``, default ``transient_tau_p * tau_p`` of strain); that steady state (positions,
lab-frame velocities and the Lees-Edwards offset, which becomes the LAMMPS box tilt) is handed to
LAMMPS, and both codes then run the SAME strain windows from it: start (not timed), timed,
observed. The spring is sized from the steady ``T`` the engine reached. Finally the whole
``sheardiff.simulate(...)`` of the paper point is timed (transient + 600 collisions per particle
and the analysis, at its default dt rule ``min(tau_p, tau_c)/50``), and the script prints the
time-to-the-same-answer ratio: LAMMPS seconds per strain (at its contact-resolving dt) times the
simulated time of that run, against the run's wall time.

Run (1 MPI rank, 1 OpenMP thread; LAMMPS is optional and not a sheardiff dependency)::

    pip install lammps mpich      # unofficial PyPI build 2025.7.22.x needs libmpi.so.12
    python benchmarks/lammps_peer.py                   # St = 10, phi = 0.15, L = 48
    python benchmarks/lammps_peer.py --St 10 --St 5    # both Stokes numbers
    python benchmarks/lammps_peer.py --L 24 --warm-strain 5 --start 0.01 --timed 0.02 \
        --observe 0.02 --engine-extra-timed 0 --repeats 1 --collisions-per-particle 50 \
        --out /tmp/lammps_smoke.json                   # smoke test, seconds

Writes ``benchmarks/lammps_peer_results.json``. Exits 0 with a message when lammps is missing.
"""
from __future__ import annotations

import argparse
import ctypes
import glob
import json
import math
import os
import platform
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.join(HERE, "lammps_peer_results.json")
#: Reduced mass of two equal spheres of mass 1. [m]
M_EFF = 0.5
#: Contact distance 2a. [a]
CONTACT = 2.0
#: Extra LAMMPS command-line arguments (``--suffix omp`` adds ``-sf omp -pk omp 1``).
LAMMPS_EXTRA_ARGS: list = []


# ----------------------------------------------------------------------------- LAMMPS loading
def load_lammps():
    """Return ``(lammps_class, None)`` or ``(None, reason)`` without raising.

    The PyPI wheel links ``libmpi.so.12``; the ``mpich`` wheel puts it in ``sys.prefix/lib``,
    which is not on the loader path, so it is preloaded with RTLD_GLOBAL when needed.
    """
    try:
        from lammps import lammps
    except Exception as exc:  # ImportError, or anything the package does at import
        return None, f"python module 'lammps' not importable ({exc.__class__.__name__}: {exc})"
    try:
        probe = lammps(cmdargs=["-nocite", "-log", "none", "-screen", "none"])
    except OSError as exc:
        libs = sorted(glob.glob(os.path.join(sys.prefix, "lib", "libmpi.so.12*")))
        if not libs:
            return None, f"liblammps failed to load ({exc}); try `pip install mpich`"
        try:
            ctypes.CDLL(libs[0], mode=ctypes.RTLD_GLOBAL)
            probe = lammps(cmdargs=["-nocite", "-log", "none", "-screen", "none"])
        except Exception as exc2:
            return None, f"liblammps failed to load even with {libs[0]} preloaded ({exc2})"
    except Exception as exc:
        return None, f"LAMMPS instance could not be created ({exc})"
    missing = [s for cat, s in (("pair", "harmonic/cut"), ("fix", "deform"), ("fix", "langevin"),
                                ("compute", "temp/deform"))
               if not probe.has_style(cat, s)]
    probe.close()
    if missing:
        return None, f"this LAMMPS build lacks styles {missing}"
    return lammps, None


# ----------------------------------------------------------------------------- physics helpers
def n_particles(phi: float, L: float) -> int:
    """``N = round(phi L^3 / (4 pi/3))`` (paper section II). [-]"""
    return int(round(phi * L**3 / (4.0 * math.pi / 3.0)))


def _g0_carnahan_starling(phi: float) -> float:
    """Hard-sphere contact value ``(1 - phi/2)/(1 - phi)^3``. [-]"""
    return (1.0 - phi / 2.0) / (1.0 - phi) ** 3


def estimate_T(St: float, phi: float, shear_rate: float = 1.0) -> tuple[float, str]:
    """A priori granular temperature, used only to size the spring and the initial Maxwellian.

    Benchmark-local estimate (not the package's theory, on purpose: it must not depend on code
    under development): steady energy balance of simple shear with elastic spheres,
    ``gamma^2 mu(T) = 3 n T / tau_p``, with the Enskog shear viscosity of hard spheres of
    diameter ``sigma = 2a`` (Chapman & Cowling),
    ``mu = mu0 [ (1/chi)(1 + 0.4 b rho chi)^2 s + 0.6014 (b rho)^2 chi ]``,
    ``mu0 = (5/16) sqrt(T/pi)/sigma^2``, ``b rho = 4 phi``, ``chi`` Carnahan-Starling, where the
    kinetic part is reduced by the drag, ``s = nu/(nu + 2/tau_p)``, ``nu = (4/5)/tau_c`` with the
    Enskog ``1/tau_c = 12 phi chi sqrt(T/pi)`` (dilute limit of the stress relaxation).
    ``mu`` scales as ``sqrt(T)`` apart from ``s``, so a fixed-point iteration on ``sqrt(T)``
    converges in a few steps. Returns ``(T, source)``. [(gamma a)^2]
    """
    tau_p = St / shear_rate
    n = phi / (4.0 * math.pi / 3.0)
    chi = _g0_carnahan_starling(phi)
    brho = 4.0 * phi
    mu0_per_sqrtT = 5.0 / (16.0 * CONTACT**2 * math.sqrt(math.pi))
    sqrtT = 1.0
    for _ in range(200):
        nu = 0.8 * 12.0 * phi * chi * sqrtT / math.sqrt(math.pi)
        s = nu / (nu + 2.0 / tau_p)
        bracket = (1.0 + 0.4 * brho * chi) ** 2 / chi * s + 0.6014 * brho**2 * chi
        new = shear_rate**2 * tau_p * mu0_per_sqrtT * bracket / (3.0 * n)
        if abs(new - sqrtT) < 1e-12 * max(1.0, new):
            sqrtT = new
            break
        sqrtT = new
    return sqrtT**2, "Enskog-viscosity energy balance (benchmark-local a priori estimate)"


def contact_parameters(T_est: float, shear_rate: float, max_overlap: float,
                       steps_per_contact: int) -> dict:
    """Spring stiffness and time step for the soft-sphere stand-in of a hard sphere.

    Fastest impacts expected: ``g_hi = 6.4 sqrt(T) + 2 gamma a`` (flux-weighted normal speeds
    ``P(g_n > x) = exp(-x^2/(4T))`` reach 6.4 sqrt(T) about once in 3e4 collisions; the shear
    adds ``2 gamma a`` across a contact). An undamped harmonic contact of stiffness ``K`` peaks
    at overlap ``g_n sqrt(m_eff/K)`` and lasts ``t_c = pi sqrt(m_eff/K)``; choose
    ``sqrt(m_eff/K) = max_overlap / g_hi`` and ``dt = t_c / steps_per_contact``.
    """
    g_hi = 6.4 * math.sqrt(T_est) + 2.0 * shear_rate
    inv_omega = max_overlap / g_hi
    K = M_EFF / inv_omega**2
    t_c = math.pi * inv_omega
    return dict(K=K, t_contact=t_c, dt=t_c / steps_per_contact, g_hi=g_hi,
                steps_per_contact=steps_per_contact, overlap_target=max_overlap)


def drag_propagator(x0, C0, t, tau_p, gamma):
    """Exact free flight under drag toward simple shear (paper section II). Returns ``(x, C)``."""
    E = math.exp(-t / tau_p)
    C = np.empty_like(C0)
    x = np.empty_like(x0)
    C[:, 0] = (C0[:, 0] - gamma * C0[:, 1] * t) * E
    C[:, 1] = C0[:, 1] * E
    C[:, 2] = C0[:, 2] * E
    x[:, 1] = x0[:, 1] + C0[:, 1] * tau_p * (1 - E)
    x[:, 2] = x0[:, 2] + C0[:, 2] * tau_p * (1 - E)
    x[:, 0] = (x0[:, 0] + gamma * x0[:, 1] * t + C0[:, 0] * tau_p * (1 - E)
               + gamma * C0[:, 1] * tau_p * (t - 2 * tau_p * (1 - E) + t * E))
    return x, C


# ----------------------------------------------------------------------------- LAMMPS side
def tilt_from_offset(delta: float, L: float) -> float:
    """LAMMPS ``xy`` tilt in ``[-L/2, L/2)`` equivalent to the Lees-Edwards offset ``delta``. [a]

    Both shift the periodic image at ``x2 + L`` by the tilt along x1; tilts differing by ``L``
    describe the same image lattice (what ``fix deform ... flip yes`` relies on)."""
    return float(delta - L * math.floor(delta / L + 0.5))


def lammps_setup(lammps_cls, x, v, L, tau_p, gamma, K, dt, skin, seed, tilt=0.0):
    """Build the sheared soft-sphere system; returns the LAMMPS instance (commands in docstring
    of the module). ``x`` in ``[0, L)^3``, ``v`` lab-frame, ``tilt`` the box ``xy`` (the
    Lees-Edwards offset of the state, :func:`tilt_from_offset`). Atom ``i`` has LAMMPS id ``i+1``;
    atoms are wrapped along x1 into the tilted cell by ``create_atoms`` (same lattice of images)."""
    lmp = lammps_cls(cmdargs=["-nocite", "-log", "none", "-screen", "none"] + list(LAMMPS_EXTRA_ARGS))
    N = len(x)
    cmds = [
        "units lj",
        "atom_style atomic",
        "atom_modify map array sort 1000 4.0",
        "boundary p p p",
        f"region box prism 0 {L} 0 {L} 0 {L} {tilt:.17g} 0 0 units box",
        "create_box 1 box",
        "mass 1 1.0",
    ]
    for c in cmds:
        lmp.command(c)
    lmp.create_atoms(N, list(range(1, N + 1)), [1] * N, np.ascontiguousarray(x).ravel().tolist(),
                     np.ascontiguousarray(v).ravel().tolist())
    if lmp.get_natoms() != N:
        raise RuntimeError(f"LAMMPS created {lmp.get_natoms()} atoms, expected {N}")
    cmds = [
        # E = k (rc - r)^2  ->  force 2k (rc - r): spring constant K = 2k
        "pair_style harmonic/cut",
        f"pair_coeff 1 1 {K / 2.0:.10g} {CONTACT}",
        f"neighbor {skin} bin",
        "neigh_modify every 1 delay 0 check yes",
        "compute tdef all temp/deform",
        "fix integ all nve",
        f"fix shear all deform 1 xy erate {gamma} remap v flip yes",
        f"fix drag all langevin 0.0 0.0 {tau_p} {seed} zero no",
        "fix_modify drag temp tdef",
        f"timestep {dt:.10g}",
        "thermo 100000000",
        "thermo_style custom step",
    ]
    for c in cmds:
        lmp.command(c)
    return lmp


def lammps_drag_check(lammps_cls, tau_p, gamma, seed=7):
    """LAMMPS fix langevin(T=0)+temp/deform against the exact drag propagator, no collisions.

    8 atoms far apart, peculiar speeds ~1, 2 time units: returns max |error| of C and of x2, x3.
    """
    L = 48.0
    rng = np.random.default_rng(seed)
    g = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    x0 = 8.0 + 24.0 * g + rng.uniform(-2, 2, g.shape)
    x0[:, 1] = 16.0 + 16.0 * g[:, 1] + rng.uniform(-2, 2, len(g))  # stay away from x2 = 0, L
    C0 = rng.normal(0.0, 1.0, x0.shape)
    v0 = C0.copy()
    v0[:, 0] += gamma * x0[:, 1]
    dt = 1e-3
    nsteps = 2000
    lmp = lammps_setup(lammps_cls, x0, v0, L, tau_p, gamma, K=1.0, dt=dt, skin=0.3, seed=seed)
    lmp.command(f"run {nsteps}")
    t = nsteps * dt
    ids = lmp.numpy.extract_atom("id").copy()
    order = np.argsort(ids)
    x = lmp.numpy.extract_atom("x")[order].copy()
    v = lmp.numpy.extract_atom("v")[order].copy()
    lmp.close()
    C = v.copy()
    C[:, 0] -= gamma * x[:, 1]
    x_ref, C_ref = drag_propagator(x0, C0, t, tau_p, gamma)
    return dict(time=t, dt=dt, max_abs_err_C=float(np.abs(C - C_ref).max()),
                max_abs_err_x23=float(np.abs(x[:, 1:] - x_ref[:, 1:]).max()),
                max_abs_C_change=float(np.abs(C_ref - C0).max()))


def _extract_vec(lmp, cid, n):
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

    ptr = lmp.extract_compute(cid, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
    return np.array([ptr[i] for i in range(n)])


def _extract_scalar(lmp, cid):
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR

    return float(lmp.extract_compute(cid, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR))


def lammps_benchmark(lammps_cls, x, v, L, St, gamma, contact, skin, strain_start, strain_timed,
                     strain_observe, sample_every, seed, repeats=3, log=print, tilt=0.0):
    """Start, time, observe. Returns a dict of measurements (see module docstring)."""
    tau_p = St / gamma
    N = len(x)
    V = L**3
    dt = contact["dt"]
    t0 = time.perf_counter()
    lmp = lammps_setup(lammps_cls, x, v, L, tau_p, gamma, contact["K"], dt, skin, seed, tilt=tilt)
    setup_s = time.perf_counter() - t0
    n_start = int(round(strain_start / (gamma * dt)))
    n_timed = int(round(strain_timed / (gamma * dt)))
    n_obs = int(round(strain_observe / (gamma * dt)))
    n_obs -= n_obs % sample_every
    log(f"  LAMMPS: N={N}, K={contact['K']:.4g}, dt={dt:.4g}, t_c={contact['t_contact']:.4g}, "
        f"{1.0 / (gamma * dt):.0f} steps/strain; start {n_start}, timed {n_timed}, observe {n_obs} steps")

    t0 = time.perf_counter()
    lmp.command(f"run {n_start} post no")
    start_s = time.perf_counter() - t0

    tim = timed_chunks(lambda k: lmp.command(f"run {k} post no"), n_timed, repeats)
    strain = n_timed * dt * gamma
    wall, cpu = tim["wall_total_s"], tim["cpu_total_s"]
    wps, cps = tim["best_wall_s_per_step"] / (gamma * dt), tim["best_cpu_s_per_step"] / (gamma * dt)
    log(f"  LAMMPS timed: {n_timed} steps in {repeats} runs, {strain:.3f} strain in {wall:.2f} s wall "
        f"({cpu:.2f} s CPU); best-of-{repeats}: {wps:.2f} s/strain wall, {cps:.2f} s/strain CPU, "
        f"{N / tim['best_wall_s_per_step']:.3g} atom-steps/s")

    # observation with diagnostics (not timed): snapshots every sample_every steps
    for c in (
        "compute coord all coord/atom cutoff 2.0",
        "compute ncont all reduce sum c_coord",
        "compute pl all pair/local dist",
        "compute rmin all reduce min c_pl inputs local",
        "compute pvir all pressure NULL virial",
        "thermo_style custom step c_tdef c_ncont c_rmin c_pvir[4] c_tdef[4]",
        "thermo_modify norm no",
    ):
        lmp.command(c)
    nsamp = n_obs // sample_every
    # Set up the new computes once; the loop uses 'pre no'. start/stop tell time-dependent fixes
    # (fix deform) the whole window -- without them 'run 0' would leave the box rate at zero.
    s0 = int(lmp.get_thermo("step"))
    s1 = s0 + nsamp * sample_every
    lmp.command(f"run 0 start {s0} stop {s1} post no")
    kin = np.zeros((nsamp, 6))
    pvir = np.zeros((nsamp, 6))
    pairs = np.zeros(nsamp)
    rmin = np.full(nsamp, np.inf)
    T_series = np.zeros(nsamp)
    w0 = time.perf_counter()
    for k in range(nsamp):
        lmp.command(f"run {sample_every} start {s0} stop {s1} pre no post no")
        kin[k] = _extract_vec(lmp, "tdef", 6)  # sum_i m C_a C_b: xx yy zz xy xz yz
        pvir[k] = _extract_vec(lmp, "pvir", 6)
        pairs[k] = 0.5 * _extract_scalar(lmp, "ncont")
        r = _extract_scalar(lmp, "rmin")
        rmin[k] = r if 0.0 < r < 1e10 else np.inf
        T_series[k] = kin[k, :3].sum() / (3 * N)
    obs_wall = time.perf_counter() - w0
    lmp.close()

    t_obs = n_obs * dt
    Tij_flat = kin.mean(axis=0) / N
    T = float(Tij_flat[:3].sum() / 3.0)
    T_ij = _sym(Tij_flat)
    Pc = _sym(pvir.mean(axis=0))
    n = N / V
    # per pair in contact for t_c: collisions per unit time = <pairs>/t_c; per particle x 2/N
    coll_rate_pairs = pairs.mean() / contact["t_contact"]
    inv_tau_c = 2.0 * coll_rate_pairs / N
    production = -gamma * (n * T_ij[0][1] + Pc[0][1])
    dissipation = 3.0 * n * T / tau_p
    half = nsamp // 2
    dTdt = _slope(np.arange(1, nsamp + 1) * sample_every * dt, T_series)
    return dict(
        N=N, L=L, phi=N * 4 * math.pi / 3 / V, St=St, tau_p=tau_p, shear_rate=gamma, initial_tilt=tilt,
        contact_model="pair_style harmonic/cut (undamped linear spring, e = 1)",
        spring_K=contact["K"], t_contact=contact["t_contact"], dt=dt,
        steps_per_contact=contact["steps_per_contact"], steps_per_strain=1.0 / (gamma * dt),
        overlap_target=contact["overlap_target"], neighbor_skin=skin,
        setup_s=setup_s, start_strain=n_start * dt * gamma, start_wall_s=start_s,
        timed_strain=strain, timed_steps=n_timed, wall_s=wall, cpu_s=cpu, timing=tim,
        wall_s_per_strain=wps, cpu_s_per_strain=cps,
        wall_s_per_strain_total=wall / strain, cpu_s_per_strain_total=cpu / strain,
        atom_steps_per_s=N / tim["best_wall_s_per_step"], atom_steps_per_cpu_s=N / tim["best_cpu_s_per_step"],
        observe_strain=t_obs * gamma, observe_samples=nsamp, sample_every=sample_every,
        observe_wall_s=obs_wall,
        T=T, T_first_half=float(T_series[:half].mean()), T_second_half=float(T_series[half:].mean()),
        T_ij=T_ij, mean_pairs_in_contact=float(pairs.mean()),
        collision_frequency=inv_tau_c, tau_c=1.0 / inv_tau_c if inv_tau_c > 0 else math.inf,
        max_overlap=float(CONTACT - rmin.min()) if np.isfinite(rmin.min()) else 0.0,
        collisional_stress=Pc,
        energy_balance_residual=(production - dissipation) / dissipation if dissipation > 0 else None,
        dT_dt=dTdt,
        energy_balance_residual_with_dTdt=((production - dissipation - 1.5 * n * dTdt) / dissipation
                                           if dissipation > 0 else None),
        T_sample_rel_std=float(T_series.std() / T_series.mean()),
        flips_note="fix deform flip yes: tilt jumps from +L/2 to -L/2 (same image lattice)",
    )


def timed_chunks(run, n_total: int, repeats: int) -> dict:
    """Call ``run(k)`` ``repeats`` times with ``k ~ n_total/repeats`` steps; wall and CPU per step.

    On a shared machine the best (minimum) per-step time of the chunks is the least disturbed
    estimate; totals and the median are kept too.
    """
    repeats = max(1, min(repeats, n_total))
    sizes = [n_total // repeats + (1 if i < n_total % repeats else 0) for i in range(repeats)]
    walls, cpus = [], []
    for k in sizes:
        w0, c0 = time.perf_counter(), time.process_time()
        run(k)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    wps = [w / k for w, k in zip(walls, sizes)]
    cps = [c / k for c, k in zip(cpus, sizes)]
    return dict(chunk_steps=sizes, chunk_wall_s=walls, chunk_cpu_s=cpus,
                wall_total_s=float(sum(walls)), cpu_total_s=float(sum(cpus)),
                best_wall_s_per_step=float(min(wps)), median_wall_s_per_step=float(np.median(wps)),
                best_cpu_s_per_step=float(min(cps)), median_cpu_s_per_step=float(np.median(cps)),
                loadavg=os.getloadavg())


def _slope(t, y):
    """Least-squares slope dy/dt. [y/time]"""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if len(t) < 2:
        return 0.0
    tc = t - t.mean()
    return float((tc * (y - y.mean())).sum() / (tc * tc).sum())


def _sym(flat6):
    xx, yy, zz, xy, xz, yz = (float(a) for a in flat6)
    return [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]


# ----------------------------------------------------------------------------- engine side
def engine_available():
    try:
        from sheardiff.sim import engine  # noqa: F401
        from sheardiff.params import SimParams  # noqa: F401
    except Exception as exc:
        return False, f"{exc.__class__.__name__}: {exc}"
    return True, None


def engine_initial_state(St, phi, L, T0, seed):
    """Engine ``init`` with a Maxwellian at ``T0`` (T0 > 0 allowed with shear, see ``params.SimParams``)."""
    from sheardiff.params import SimParams
    from sheardiff.sim import engine

    params = SimParams(St=St, phi=phi, L=L, T0=T0, seed=seed)
    return params, engine.init(params)


def engine_warmup(params, state, strain, n_records=50, log=print):
    """Run the engine ``strain`` units past its initial state (the transient); returns the final
    state and the T record. The last quarter's mean T against the quarter before says whether
    the transient is over (``steady_drift``)."""
    from sheardiff.sim import engine

    gamma = params.shear_rate
    n_total = max(n_records, int(round(strain / (gamma * state.dt))))
    per = max(1, n_total // n_records)
    N = params.N
    T_rec, t_rec = [], []
    w0 = time.perf_counter()
    for _ in range(n_records):
        state = engine.advance(state, params, per)
        C = np.asarray(state.peculiar_velocity(params.shear_rate))
        T_rec.append(float((C * C).sum() / (3 * N)))
        t_rec.append(float(state.time))
    wall = time.perf_counter() - w0
    q = max(1, n_records // 4)
    T_last, T_prev = float(np.mean(T_rec[-q:])), float(np.mean(T_rec[-2 * q:-q]))
    drift = (T_last - T_prev) / T_prev if T_prev > 0 else float("nan")
    log(f"  engine warm-up: {state.time * gamma:.3g} strain in {wall:.1f} s; T {T_rec[0]:.4g} -> "
        f"{T_last:.4g} (last quarter vs the one before: {drift:+.2%})")
    return state, dict(strain=state.time * gamma, wall_s=wall, T_record=T_rec, t_record=t_rec,
                       T_last_quarter=T_last, T_previous_quarter=T_prev, steady_drift=drift,
                       lees_edwards_offset=float(params.L * (state.time * gamma - math.floor(state.time * gamma))))


def simulate_point(St, phi, L, seed, T0, collisions_per_particle, log=print):
    """The whole ``sheardiff.simulate`` of one paper point (transient, averaging, analysis)."""
    import warnings

    import sheardiff

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        w0, c0 = time.perf_counter(), time.process_time()
        res = sheardiff.simulate(St=St, phi=phi, L=L, seed=seed, T0=T0,
                                 collisions_per_particle=collisions_per_particle)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    s, d = res.summary_data, res.diagnostics
    out = dict(wall_s=wall, cpu_s=cpu, simulated_time=float(s["time"]), t_steady=float(d["t_steady"]),
               averaging_time=float(d["averaging_time"]), steps=int(s["steps"]), dt=float(s["dt"]),
               T=float(s["T"]), collision_frequency=float(s["collision_frequency"]),
               n_collisions_averaging=int(s["n_collisions"]), D22=float(np.asarray(s["D"])[1, 1]),
               energy_balance_residual=float(s["energy_balance_residual"]),
               T0=T0, collisions_per_particle=collisions_per_particle,
               warnings=sorted({str(w.message) for w in caught if "nopython" not in str(w.message)}))
    log(f"  sheardiff.simulate(St={St:g}, phi={phi:g}, L={L:g}, T0={T0:g}): {wall:.1f} s wall "
        f"({cpu:.1f} s CPU) for t = {out['simulated_time']:.4g} (transient {out['t_steady']:.4g}); "
        f"T = {out['T']:.4g}, 1/tau_c = {out['collision_frequency']:.4g}, D22 = {out['D22']:.4g}")
    return out


def engine_benchmark(params, state, strain_start, strain_timed, strain_observe, n_samples, repeats=3,
                     extra_timed=3.0, log=print):
    """Hard-sphere engine from ``state``: warm-up (compile), start, timed, observed windows."""
    from sheardiff.sim import engine

    gamma = params.shear_rate
    N, V = params.N, params.volume
    from sheardiff import settings

    p = params
    dt = float(settings.time_step(St=p.St, tau_p=p.tau_p, phi=p.phi, e=p.e, shear_rate=p.shear_rate, T0=p.T0, rule="paper"))  # the paper rule
    w0 = time.perf_counter()
    state = engine.advance(state, params, 1)  # numba compile (or cache load) excluded from timing
    compile_s = time.perf_counter() - w0
    n_start = max(0, int(round(strain_start / (gamma * dt))) - 1)
    n_timed = max(1, int(round(strain_timed / (gamma * dt))))
    n_obs = max(n_samples, int(round(strain_observe / (gamma * dt))))
    per = max(1, n_obs // n_samples)
    log(f"  engine: dt={dt:.4g}, {1.0 / (gamma * dt):.0f} steps/strain; compile/first step "
        f"{compile_s:.1f} s; start {n_start}, timed {n_timed}, observe {per * n_samples} steps")
    w0 = time.perf_counter()
    state = engine.advance(state, params, n_start)
    start_s = time.perf_counter() - w0
    coll0 = state.n_collisions
    box = [state]

    def _run(k):
        box[0] = engine.advance(box[0], params, k)

    tim = timed_chunks(_run, n_timed, repeats)
    state = box[0]
    strain = n_timed * dt * gamma
    wall, cpu = tim["wall_total_s"], tim["cpu_total_s"]
    wps, cps = tim["best_wall_s_per_step"] / (gamma * dt), tim["best_cpu_s_per_step"] / (gamma * dt)
    coll_timed = state.n_collisions - coll0
    log(f"  engine timed: {n_timed} steps in {repeats} runs, {strain:.3f} strain in {wall:.2f} s wall "
        f"({cpu:.2f} s CPU); best-of-{repeats}: {wps:.3f} s/strain wall, {cps:.3f} s/strain CPU, "
        f"{N / tim['best_wall_s_per_step']:.3g} atom-steps/s, {coll_timed / wall:.3g} collisions/s")
    t_begin = state.time
    coll_begin = state.n_collisions
    vir_begin = np.array(state.virial, dtype=float).copy()
    kin = np.zeros((n_samples, 3, 3))
    for k in range(n_samples):
        state = engine.advance(state, params, per)
        C = np.asarray(state.peculiar_velocity(params.shear_rate))
        kin[k] = C.T @ C / N
    t_obs = state.time - t_begin
    state_after_obs = state
    extra = None
    if extra_timed > 0:  # the engine is cheap: time a longer window after the observation too
        box[0] = state
        n_extra = max(repeats, int(round(extra_timed / (gamma * dt))))
        extra = timed_chunks(_run, n_extra, repeats)
        wps = min(wps, extra["best_wall_s_per_step"] / (gamma * dt))
        cps = min(cps, extra["best_cpu_s_per_step"] / (gamma * dt))
        log(f"  engine extra timing: {n_extra} steps in {repeats} runs, best {wps:.3f} s/strain wall, "
            f"{cps:.3f} s/strain CPU (best over both windows)")
    state = state_after_obs
    T_ij = kin.mean(axis=0)
    T = float(np.trace(T_ij) / 3)
    Pc = (np.array(state.virial, dtype=float) - vir_begin) / (V * t_obs)
    inv_tau_c = 2.0 * (state.n_collisions - coll_begin) / (N * t_obs)
    n = N / V
    production = -gamma * (n * T_ij[0, 1] + Pc[0, 1])
    dissipation = 3.0 * n * T / params.tau_p
    half = n_samples // 2
    Ts = np.trace(kin, axis1=1, axis2=2) / 3
    dTdt = _slope(np.arange(1, n_samples + 1) * per * dt, Ts)
    return dict(
        N=N, dt=dt, steps_per_strain=1.0 / (gamma * dt), compile_or_first_step_s=compile_s,
        start_strain=(n_start + 1) * dt * gamma, start_wall_s=start_s,
        timed_strain=strain, timed_steps=n_timed, wall_s=wall, cpu_s=cpu, timing=tim,
        timing_extra=extra, wall_s_per_strain=wps, cpu_s_per_strain=cps,
        wall_s_per_strain_total=wall / strain, cpu_s_per_strain_total=cpu / strain,
        atom_steps_per_s=N / (wps * gamma * dt), collisions_in_timed=int(coll_timed),
        observe_strain=t_obs * gamma, observe_samples=n_samples,
        T=T, T_first_half=float(Ts[:half].mean()), T_second_half=float(Ts[half:].mean()),
        T_ij=T_ij.tolist(), T_sample_rel_std=float(Ts.std() / Ts.mean()), collision_frequency=inv_tau_c,
        tau_c=1.0 / inv_tau_c if inv_tau_c > 0 else math.inf,
        collisional_stress=Pc.tolist(), max_overlap=float(state.max_overlap),
        energy_balance_residual=(production - dissipation) / dissipation if dissipation > 0 else None,
        dT_dt=dTdt,
        energy_balance_residual_with_dTdt=((production - dissipation - 1.5 * n * dTdt) / dissipation
                                           if dissipation > 0 else None),
    )


# ----------------------------------------------------------------------------- orchestration
def time_to_answer(res, tau_c, tau_p, gamma, collisions_per_particle, transient_tau_p):
    """Wall (and CPU) seconds for ``transient_tau_p * tau_p`` of transient plus the averaging
    window in which each particle has ``collisions_per_particle`` collisions (``t = cpp tau_c``)."""
    t_sim = transient_tau_p * tau_p + collisions_per_particle * tau_c
    return dict(simulated_time=t_sim, wall_s=res["wall_s_per_strain"] * gamma * t_sim,
                cpu_s=res["cpu_s_per_strain"] * gamma * t_sim)


def run_case(lammps_cls, St, args, log=print):
    gamma = 1.0
    L, phi = args.L, args.phi
    N = n_particles(phi, L)
    if args.T_est is not None:
        T_est, T_src = args.T_est, "--T-est"
    else:
        T_est, T_src = estimate_T(St, phi, gamma)
    log(f"\n=== St = {St}, phi = {phi}, L = {L}, N = {N}: T_est = {T_est:.3g} ({T_src}) ===")
    # The engine's initial state (non-overlapping seeding, Maxwellian at T_est), run past the
    # transient by the engine; that steady state is the start of both codes' windows.
    params, eng_state = engine_initial_state(St, phi, L, T_est, args.seed)
    warm_strain = (args.warm_strain if args.warm_strain is not None
                   else args.transient_tau_p * St)
    eng_state, warm = engine_warmup(params, eng_state, warm_strain, log=log)
    T_size = warm["T_last_quarter"] if warm["T_last_quarter"] > 0 else T_est
    contact = contact_parameters(T_size, gamma, args.max_overlap, args.steps_per_contact)
    x0 = np.array(eng_state.x, dtype=float)
    v0 = np.array(eng_state.v, dtype=float)
    tilt = tilt_from_offset(warm["lees_edwards_offset"], L)
    init_src = (f"sheardiff engine steady state after {warm['strain']:.3g} strain from engine.init "
                "(same state, Lees-Edwards offset as box tilt, for both codes)")
    have_engine, why = (False, "disabled by --no-engine") if args.no_engine else (True, None)
    case = dict(St=St, phi_requested=phi, L=L, N=N, T_est=T_est, T_est_source=T_src,
                T_spring_sizing=T_size, initial_state=init_src, warmup=warm, initial_tilt=tilt)
    if lammps_cls is not None:
        case["lammps"] = lammps_benchmark(
            lammps_cls, x0, v0, L, St, gamma, contact, args.skin, args.start, args.timed,
            args.observe, args.sample_every, args.seed + 1, repeats=args.repeats, log=log, tilt=tilt)
        lm = case["lammps"]
        log(f"  LAMMPS observed: T = {lm['T']:.4g} (halves {lm['T_first_half']:.4g}, "
            f"{lm['T_second_half']:.4g}), 1/tau_c = {lm['collision_frequency']:.4g}, "
            f"max overlap = {lm['max_overlap']:.3g} a, energy-balance residual = "
            f"{lm['energy_balance_residual']:.3g} ({lm['energy_balance_residual_with_dTdt']:.3g} with dT/dt)")
    if have_engine:
        try:
            case["engine"] = engine_benchmark(params, eng_state, args.start, args.timed, args.observe,
                                              args.engine_samples, repeats=args.repeats,
                                              extra_timed=args.engine_extra_timed, log=log)
            en = case["engine"]
            log(f"  engine observed: T = {en['T']:.4g} (halves {en['T_first_half']:.4g}, "
                f"{en['T_second_half']:.4g}), 1/tau_c = {en['collision_frequency']:.4g}, "
                f"max overlap = {en['max_overlap']:.3g} a, energy-balance residual = "
                f"{en['energy_balance_residual']:.3g} ({en['energy_balance_residual_with_dTdt']:.3g} with dT/dt)")
        except Exception as exc:
            case["engine_error"] = f"{exc.__class__.__name__}: {exc}"
            log(f"  engine run failed: {case['engine_error']}")
    else:
        case["engine_skipped"] = why
        log(f"  engine part skipped: {why}")
    # cheaper / more accurate soft-sphere settings: how far can the peer be pushed?
    if lammps_cls is not None:
        for spec in args.variant or []:
            ov, spc = spec.split(":")
            c2 = contact_parameters(T_size, gamma, float(ov), int(spc))
            log(f"  LAMMPS variant: max overlap target {ov}, {spc} steps per contact")
            var = lammps_benchmark(lammps_cls, x0, v0, L, St, gamma, c2, args.skin, args.start,
                                   args.timed, args.observe, args.sample_every, args.seed + 1,
                                   repeats=args.repeats, log=log, tilt=tilt)
            log(f"  LAMMPS variant observed: T = {var['T']:.4g}, 1/tau_c = {var['collision_frequency']:.4g}, "
                f"max overlap = {var['max_overlap']:.3g} a, {var['wall_s_per_strain']:.2f} s/strain")
            if "engine" in case:
                var["ratio_over_engine_wall_per_strain"] = (
                    var["wall_s_per_strain"] / case["engine"]["wall_s_per_strain"])
                var["ratio_over_engine_cpu_per_strain"] = (
                    var["cpu_s_per_strain"] / case["engine"]["cpu_s_per_strain"])
                log(f"  variant RATIO LAMMPS/engine wall per strain = "
                    f"{var['ratio_over_engine_wall_per_strain']:.3g} (CPU {var['ratio_over_engine_cpu_per_strain']:.3g})")
            case.setdefault("lammps_variants", []).append(var)
    # time to the same answer: same transient (in tau_p) and 600 collisions per particle
    tau_p = St / gamma
    if "lammps" in case:
        tau_c = case.get("engine", case["lammps"])["tau_c"]
        case["time_to_answer_assumptions"] = dict(
            transient_tau_p=args.transient_tau_p, collisions_per_particle=args.collisions_per_particle,
            tau_c_used=tau_c, tau_c_from="engine" if "engine" in case else "lammps")
        case["lammps_time_to_answer"] = time_to_answer(
            case["lammps"], tau_c, tau_p, gamma, args.collisions_per_particle,
            args.transient_tau_p)
        if "engine" in case:
            en = case["engine"]
            case["engine_time_to_answer"] = time_to_answer(
                en, tau_c, tau_p, gamma, args.collisions_per_particle,
                args.transient_tau_p)
            case["ratio_lammps_over_engine_wall_per_strain"] = (
                case["lammps"]["wall_s_per_strain"] / en["wall_s_per_strain"])
            case["ratio_lammps_over_engine_cpu_per_strain"] = (
                case["lammps"]["cpu_s_per_strain"] / en["cpu_s_per_strain"])
            log(f"  RATIO LAMMPS/engine wall per strain = "
                f"{case['ratio_lammps_over_engine_wall_per_strain']:.3g} "
                f"(CPU {case['ratio_lammps_over_engine_cpu_per_strain']:.3g}); time to answer "
                f"(t = {case['lammps_time_to_answer']['simulated_time']:.0f}): LAMMPS "
                f"{case['lammps_time_to_answer']['wall_s']:.0f} s wall / {case['lammps_time_to_answer']['cpu_s']:.0f} s CPU"
                f" vs engine {case['engine_time_to_answer']['wall_s']:.0f} s wall / "
                f"{case['engine_time_to_answer']['cpu_s']:.0f} s CPU")
        else:
            log(f"  LAMMPS time to answer (t = {case['lammps_time_to_answer']['simulated_time']:.0f}, "
                f"tau_c from LAMMPS): {case['lammps_time_to_answer']['wall_s']:.0f} s")
    # the whole paper point: sheardiff.simulate against LAMMPS over the same simulated time
    if have_engine and not args.no_simulate:
        try:
            sim = simulate_point(St, phi, L, args.seed, args.simulate_T0, args.collisions_per_particle, log=log)
            case["simulate"] = sim
            if "lammps" in case:
                lm = case["lammps"]
                t_sim = sim["simulated_time"]
                lw, lc = lm["wall_s_per_strain"] * gamma * t_sim, lm["cpu_s_per_strain"] * gamma * t_sim
                case["paper_point"] = dict(
                    simulated_time=t_sim, transient_time=sim["t_steady"], averaging_time=sim["averaging_time"],
                    lammps_wall_s_estimated=lw, lammps_cpu_s_estimated=lc,
                    simulate_wall_s=sim["wall_s"], simulate_cpu_s=sim["cpu_s"],
                    ratio_wall=lw / sim["wall_s"], ratio_cpu=lc / sim["cpu_s"],
                    note="LAMMPS steady-state s/strain (timed window) x the simulated time of this "
                         "simulate() run (its own transient + averaging), against simulate()'s "
                         "whole wall / CPU time")
                pp = case["paper_point"]
                log(f"  PAPER POINT (t = {t_sim:.4g}: transient {sim['t_steady']:.4g} + averaging "
                    f"{sim['averaging_time']:.4g}): LAMMPS {lw:.0f} s wall / {lc:.0f} s CPU (estimated) vs "
                    f"sheardiff.simulate {sim['wall_s']:.1f} s wall / {sim['cpu_s']:.1f} s CPU -> "
                    f"RATIO {pp['ratio_wall']:.3g} wall, {pp['ratio_cpu']:.3g} CPU")
        except Exception as exc:
            case["simulate_error"] = f"{exc.__class__.__name__}: {exc}"
            log(f"  simulate() failed: {case['simulate_error']}")
    return case


def markdown_summary(results: dict) -> str:
    """The README table: one row per (St, code/setting)."""
    rows = ["| St | code (contact setting) | steps/strain | s/strain wall | s/strain CPU | atom-steps/s "
            "| T | 1/tau_c | max overlap [a] | energy bal. (with dT/dt) | time to answer [CPU s] |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in results["cases"]:
        items = []
        if "lammps" in c:
            lm = c["lammps"]
            items.append((f"LAMMPS ({lm['overlap_target']:g} a, {lm['steps_per_contact']} steps/contact)", lm))
        for var in c.get("lammps_variants", []):
            items.append((f"LAMMPS ({var['overlap_target']:g} a, {var['steps_per_contact']} steps/contact)", var))
        if "engine" in c:
            items.append(("sheardiff engine (hard spheres)", c["engine"]))
        tau_c = c.get("time_to_answer_assumptions", {}).get("tau_c_used")
        for name, d in items:
            tta = (d["cpu_s_per_strain"] * (c["time_to_answer_assumptions"]["transient_tau_p"] * c["St"]
                                             + c["time_to_answer_assumptions"]["collisions_per_particle"] * tau_c)
                   if tau_c else float("nan"))
            rows.append(f"| {c['St']:g} | {name} | {d['steps_per_strain']:.0f} | {d['wall_s_per_strain']:.3g} | "
                        f"{d['cpu_s_per_strain']:.3g} | {d['atom_steps_per_s']:.3g} | {d['T']:.4g} | "
                        f"{d['collision_frequency']:.4g} | {d['max_overlap']:.2g} | "
                        f"{d['energy_balance_residual']:+.3f} ({d['energy_balance_residual_with_dTdt']:+.3f}) | "
                        f"{tta:.0f} |")
        if "engine" in c and "lammps" in c:
            rows.append(f"| {c['St']:g} | **ratio LAMMPS/engine** | | "
                        f"**{c['ratio_lammps_over_engine_wall_per_strain']:.3g}** | "
                        f"**{c['ratio_lammps_over_engine_cpu_per_strain']:.3g}** | | | | | | |")
    pts = [c for c in results["cases"] if "paper_point" in c]
    if pts:
        rows += ["", "| St | simulated time (transient + averaging) | LAMMPS est. wall / CPU s | "
                     "sheardiff.simulate wall / CPU s | ratio wall / CPU |", "|---|---|---|---|---|"]
        for c in pts:
            pp = c["paper_point"]
            rows.append(f"| {c['St']:g} | {pp['simulated_time']:.4g} ({pp['transient_time']:.4g} + "
                        f"{pp['averaging_time']:.4g}) | {pp['lammps_wall_s_estimated']:.0f} / "
                        f"{pp['lammps_cpu_s_estimated']:.0f} | {pp['simulate_wall_s']:.1f} / "
                        f"{pp['simulate_cpu_s']:.1f} | **{pp['ratio_wall']:.3g}** / **{pp['ratio_cpu']:.3g}** |")
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--St", type=float, action="append", help="Stokes number(s); default 10")
    ap.add_argument("--phi", type=float, default=0.15)
    ap.add_argument("--L", type=float, default=48.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--warm-strain", type=float, default=None,
                    help="engine strain from its initial state to the steady state handed to both "
                         "codes [-]; default transient_tau_p * St")
    ap.add_argument("--start", type=float, default=0.5,
                    help="strain from the steady state before timing, both codes [-]")
    ap.add_argument("--timed", type=float, default=1.0, help="timed strain window [-]")
    ap.add_argument("--observe", type=float, default=1.0, help="strain window with diagnostics [-]")
    ap.add_argument("--repeats", type=int, default=3,
                    help="the timed window is split into this many runs; best-of is reported")
    ap.add_argument("--engine-extra-timed", type=float, default=3.0,
                    help="extra engine timing window after the observation [strain]")
    ap.add_argument("--sample-every", type=int, default=10, help="LAMMPS steps between snapshots")
    ap.add_argument("--engine-samples", type=int, default=200, help="engine snapshots in observe")
    ap.add_argument("--steps-per-contact", type=int, default=50)
    ap.add_argument("--max-overlap", type=float, default=0.01, help="target overlap at fast impacts [a]")
    ap.add_argument("--skin", type=float, default=0.4, help="LAMMPS neighbour skin [a]")
    ap.add_argument("--transient-tau-p", type=float, default=5.0,
                    help="transient in units of tau_p: default warm-up and time-to-answer formula")
    ap.add_argument("--collisions-per-particle", type=float, default=600.0)
    ap.add_argument("--T-est", type=float, default=None,
                    help="a priori T (spring sizing and initial Maxwellian); default: theory estimate")
    ap.add_argument("--variant", action="append", metavar="OVERLAP:STEPS",
                    help="extra LAMMPS run with another max-overlap target and steps per contact, "
                         "e.g. 0.05:20 (repeatable)")
    ap.add_argument("--suffix", default=None, help="LAMMPS accelerator suffix, e.g. omp or opt (1 thread)")
    ap.add_argument("--no-engine", action="store_true")
    ap.add_argument("--no-simulate", action="store_true",
                    help="skip timing the whole sheardiff.simulate() of the paper point")
    ap.add_argument("--simulate-T0", type=float, default=0.0,
                    help="T0 of the simulate() run (default 0: simulate's own default)")
    ap.add_argument("--no-drag-check", action="store_true")
    ap.add_argument("--out", default=DEFAULT_OUT)
    args = ap.parse_args(argv)
    if args.suffix:
        LAMMPS_EXTRA_ARGS[:] = ["-sf", args.suffix] + (["-pk", "omp", "1"] if args.suffix == "omp" else [])
    St_list = args.St or [10.0]

    lammps_cls, why = load_lammps()
    if lammps_cls is None:
        print(f"SKIP: LAMMPS peer benchmark needs the optional 'lammps' package: {why}")
        print("      (pip install lammps mpich; LAMMPS is not a sheardiff dependency)")
        return 0
    ok, why = engine_available()
    if not ok:
        print(f"SKIP: the sheardiff engine does not import ({why}); both codes start from its state")
        return 0
    from lammps import lammps as _l

    probe = _l(cmdargs=["-nocite", "-log", "none", "-screen", "none"])
    lversion = probe.version()
    probe.close()
    print(f"LAMMPS {lversion} (python module lammps), 1 MPI rank, OMP_NUM_THREADS="
          f"{os.environ.get('OMP_NUM_THREADS')}; load average {os.getloadavg()}")
    results = dict(
        benchmark="LAMMPS soft-sphere peer vs sheardiff hard-sphere engine",
        lammps_version=lversion, mpi_ranks=1, omp_threads=os.environ.get("OMP_NUM_THREADS"),
        host=dict(machine=platform.machine(), cpus=os.cpu_count(), python=platform.python_version(),
                  loadavg_at_start=os.getloadavg()),
        started_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        arguments=vars(args) | {"St": St_list}, lammps_extra_args=list(LAMMPS_EXTRA_ARGS),
        cases=[],
    )
    if not args.no_drag_check:
        for St in St_list:
            chk = lammps_drag_check(lammps_cls, St, 1.0)
            print(f"drag check (fix langevin T=0 + temp/deform vs exact propagator, St={St}): "
                  f"max |dC| = {chk['max_abs_err_C']:.2e} (C changed by up to {chk['max_abs_C_change']:.2f}), "
                  f"max |dx2,3| = {chk['max_abs_err_x23']:.2e}")
            results.setdefault("drag_check", {})[str(St)] = chk
    for St in St_list:
        results["cases"].append(run_case(lammps_cls, St, args))
        results["loadavg_at_end"] = os.getloadavg()
        with open(args.out, "w") as fh:  # written after each case so partial results survive
            json.dump(results, fh, indent=2, default=float)
    print("\n" + markdown_summary(results))
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
