#!/usr/bin/env python
"""Peer benchmark: Smallenburg's event-driven hard-sphere code against the sheardiff engine.

The peer is the variant ``Single`` of F. Smallenburg, "Efficient event-driven simulations of
hard spheres", Eur. Phys. J. E 45, 22 (2022) (MIT; a copy lives in
``shared/peers/edmd/Single``). Both codes simulate the same system: ``N`` elastic hard spheres in
a periodic cube at volume fraction ``phi``, in equilibrium (no shear, no drag), temperature 1,
for about the same number of collisions per particle. The script

1. seeds positions with sheardiff's own ``engine.init(SimParams(phi, L, shear_rate=0,
   tau_p=inf, T0=1))`` (at phi > 0.25 a lattice melted by exact hard-sphere dynamics) and writes
   them in the peer's ``.sph`` format in units of the diameter ``sigma = 2a``;
2. copies the peer source into a build folder (``benchmarks/.build/edmd`` by default, ignored by
   git; the shared copy is never touched), patches the copy's globals (run length, output
   interval, seed, thermostat off for a microcanonical run, one extra line that prints the
   collision counter at the end) and compiles it with the flags of the peer's own Makefile;
3. runs the peer ``--repeat`` times (best wall time kept) and once with ``maxtime = 0`` to
   measure its fixed start-up cost (reading the file, neighbour lists, final snapshot);
4. runs the sheardiff engine from the same positions for the same simulated time (one
   ``engine.advance`` call, numba compile/cache load excluded), then the whole
   ``sheardiff.simulate(...)`` in process and the ``sheardiff simulate`` CLI as a subprocess;
5. prints wall microseconds per collision of each, the ratios, and the physics check.

Units. The peer measures lengths in ``sigma``, time in ``sqrt(m sigma^2/kT)`` and prints the
reduced pressure ``P* = P sigma^3/kT``. sheardiff uses ``a = 1`` (``sigma = 2``), ``m = 1``,
``T = <C.C>/3``; its time unit at temperature ``T`` is ``sqrt(m a^2/T)``, so
``omega_peer = omega_sheardiff * 2/sqrt(T)`` (collision frequency per particle) and
``P* = 8 P / T`` with ``P = n T + tr(P^c)/3``.

Run::

    python benchmarks/edmd_peer.py                      # N = 4000, phi = 0.30, 100 coll./particle
    python benchmarks/edmd_peer.py --N 4000 --phi 0.3 --collisions-per-particle 200 --repeat 3 \\
        --json benchmarks/edmd_peer_results.json

Exits 0 with a ``SKIP:`` line when ``gcc`` or the peer source is missing, 1 when the physics
check fails (``--tolerance``, default 2 %; at N = 500 and 10 collisions per particle the
statistical scatter alone is a few per cent, so judge it at N ~ 4000 and >= 100).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
DEFAULT_BUILD = os.path.join(HERE, ".build", "edmd")
#: Where the peer source may be: the repo's shared/ or the one beside the checkout.
PEER_CANDIDATES = (
    os.path.join(REPO, "shared", "peers", "edmd", "Single"),
    os.path.join(os.path.dirname(REPO), "shared", "peers", "edmd", "Single"),
    "/work/shared/peers/edmd/Single",
)
PEER_FILES = ("mdSingle.c", "mdSingle.h", "mt19937ar.c", "Makefile")
SPHERE_VOLUME = 4.0 * math.pi / 3.0  # a = 1


# ----------------------------------------------------------------------------- reference physics
def g0_cs(phi: float) -> float:
    """Carnahan-Starling contact value ``(1 - phi/2)/(1 - phi)^3``. [-]"""
    return (1.0 - 0.5 * phi) / (1.0 - phi) ** 3


def enskog_frequency_peer_units(phi: float) -> float:
    """Enskog collision frequency per particle ``24 phi g0 / sqrt(pi)`` at kT = m = sigma = 1. [1/tau]"""
    return 24.0 * phi * g0_cs(phi) / math.sqrt(math.pi)


def cs_reduced_pressure(phi: float) -> float:
    """Carnahan-Starling ``P sigma^3/kT = (6 phi/pi) (1 + phi + phi^2 - phi^3)/(1 - phi)^3``. [-]"""
    return 6.0 * phi / math.pi * (1 + phi + phi**2 - phi**3) / (1 - phi) ** 3


def box_side(N: int, phi: float) -> float:
    """Side ``L`` (in ``a``) holding ``N`` spheres of radius 1 at volume fraction ``phi``. [a]"""
    return (N * SPHERE_VOLUME / phi) ** (1.0 / 3.0)


# ----------------------------------------------------------------------------- peer build / run
def find_peer(path: str | None):
    cands = [path] if path else [os.environ.get("EDMD_PEER_SRC")] + list(PEER_CANDIDATES)
    for c in cands:
        if c and all(os.path.isfile(os.path.join(c, f)) for f in PEER_FILES[:3]):
            return os.path.abspath(c)
    return None


def makefile_cflags(makefile: str) -> str:
    """``CFLAGS=...`` of the peer's Makefile (the flags its author benchmarks with)."""
    with open(makefile) as fh:
        for line in fh:
            m = re.match(r"\s*CFLAGS\s*=\s*(.*)$", line)
            if m:
                return m.group(1).strip()
    return "-O3"


#: (pattern, replacement) applied to a COPY of mdSingle.c; each must match exactly once.
def _patches(maxtime: float, writeinterval: float, seed: int):
    return [
        (r"^double maxtime = [^;]*;", f"double maxtime = {maxtime!r};"),
        (r"^int makesnapshots = [^;]*;", "int makesnapshots = 0;"),
        (r"^double writeinterval = [^;]*;", f"double writeinterval = {writeinterval!r};"),
        (r"^double snapshotinterval = [^;]*;", f"double snapshotinterval = {writeinterval!r};"),
        (r"^int initialconfig = [^;]*;", "int initialconfig = 0;"),
        (r'^char inputfilename\[100\] = "[^"]*";', 'char inputfilename[100] = "init.sph";'),
        (r"^const int usethermostat = [^;]*;", "const int usethermostat = 0;"),
        (r"unsigned long seed = [^;]*;", f"unsigned long seed = {int(seed)};"),
        # output only: the final collision count (printstuff prints none)
        (r'(    printf\("Total time simulated  : %lf\\n", simtime\);)',
         r'\1\n    printf("Collisions            : %u\\n", colcounter);'),
    ]


def build_peer(src: str, build_dir: str, tag: str, maxtime: float, writeinterval: float, seed: int,
               cflags: str) -> str:
    """Copy, patch and compile the peer into ``build_dir/tag``; returns the binary's path."""
    d = os.path.join(build_dir, tag)
    os.makedirs(d, exist_ok=True)
    for f in PEER_FILES:
        if os.path.isfile(os.path.join(src, f)):
            shutil.copyfile(os.path.join(src, f), os.path.join(d, f))
    path = os.path.join(d, "mdSingle.c")
    with open(path) as fh:
        text = fh.read()
    for pat, rep in _patches(maxtime, writeinterval, seed):
        text, k = re.subn(pat, rep, text, count=0, flags=re.M)
        if k != 1:
            raise RuntimeError(f"peer source changed: pattern {pat!r} matched {k} times in {path}")
    with open(path, "w") as fh:
        fh.write(text)
    exe = os.path.join(d, "md")
    cmd = ["gcc", *cflags.split(), "mdSingle.c", "-o", "md", "-lm"]
    res = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"gcc failed ({' '.join(cmd)}):\n{res.stderr}")
    return exe


def write_sph(path: str, x: np.ndarray, L: float) -> None:
    """Positions (units of ``a``) as a peer ``.sph`` frame in units of ``sigma = 2a``, radius 0.5."""
    s = np.asarray(x, dtype=float) / 2.0
    Ls = float(L) / 2.0
    with open(path, "w") as fh:
        fh.write(f"{len(s)}\n{Ls!r} {Ls!r} {Ls!r}\n")
        for p in s:
            fh.write(f"a {float(p[0])!r} {float(p[1])!r} {float(p[2])!r} 0.5\n")


_LINE = re.compile(r"Simtime: ([-\d.eE+]+), Collisions: (\d+), Press: ([-\d.eE+naif]+), T: ([-\d.eE+naif]+)")


def parse_peer(stdout: str) -> dict:
    """Series of the periodic lines and the end-of-run summary printed by the peer."""
    series = [tuple(float(g) for g in m.groups()) for m in _LINE.finditer(stdout)]
    out = dict(series=series)
    m = re.search(r"Collisions\s+:\s+(\d+)", stdout)
    out["collisions"] = int(m.group(1)) if m else (int(series[-1][1]) if series else 0)
    m = re.search(r"Total time simulated\s+:\s+([-\d.eE+]+)", stdout)
    out["time"] = float(m.group(1)) if m else float("nan")
    m = re.search(r"Measured pressure\s+:\s+([-\d.eE+]+) \+ ([-\d.eE+]+) = ([-\d.eE+]+)", stdout)
    out["pressure"] = float(m.group(3)) if m else float("nan")
    m = re.search(r"Average kinetic energy:\s+([-\d.eE+]+)", stdout)
    out["T"] = float(m.group(1)) / 1.5 if m else float("nan")
    m = re.search(r"Packing fraction\s+:\s+([-\d.eE+]+)", stdout)
    out["phi"] = float(m.group(1)) if m else float("nan")
    return out


def run_peer(exe: str, sph_path: str) -> dict:
    """One run of the peer binary in its folder; wall and CPU seconds of the process."""
    d = os.path.dirname(exe)
    shutil.copyfile(sph_path, os.path.join(d, "init.sph"))
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    res = subprocess.run([exe], cwd=d, capture_output=True, text=True)
    wall = time.perf_counter() - w0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if res.returncode != 0:
        raise RuntimeError(f"peer exited with {res.returncode}:\n{res.stdout[-2000:]}\n{res.stderr[-2000:]}")
    out = parse_peer(res.stdout)
    out.update(wall_s=wall, cpu_s=(r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime))
    return out


# ----------------------------------------------------------------------------- sheardiff side
def engine_state(N, phi, L, seed, equilibrate_cpp):
    """Seeded state (engine.init), optionally equilibrated, velocities rescaled to T = 1 exactly."""
    from sheardiff.params import SimParams
    from sheardiff.sim import engine

    params = SimParams(phi=phi, L=L, shear_rate=0.0, tau_p=math.inf, T0=1.0, seed=seed)
    if params.N != N:
        raise RuntimeError(f"SimParams gives N = {params.N}, expected {N}")
    w0 = time.perf_counter()
    state = engine.init(params)
    init_s = time.perf_counter() - w0
    if equilibrate_cpp > 0:
        steps = max(1, int(math.ceil(equilibrate_cpp * float(_enskog_tau_c(params)) / state.dt)))
        state = engine.advance(state, params, steps)
    # the peer draws its own Maxwellian and rescales it to T = 1; do the same here
    C = state.peculiar_velocity(params.shear_rate)
    T = float((C * C).sum() / (3 * N))
    v = state.v * (1.0 / math.sqrt(T))
    state = engine.make_state(state.x, v, state.dt)
    return params, state, init_s


def _enskog_tau_c(params):
    from sheardiff import theory

    return theory.a_priori_tau_c(params.St, params.phi, params.e, params.shear_rate, params.T0)


def engine_physics(state, params, t) -> dict:
    """Collision frequency and reduced pressure in the PEER's units from a run of length ``t``."""
    N, V = params.N, params.volume
    C = state.peculiar_velocity(params.shear_rate)
    T = float((C * C).sum() / (3 * N))
    omega = 2.0 * state.n_collisions / (N * t)          # per particle, sheardiff time unit
    P = N / V * T + float(np.trace(state.virial)) / (3.0 * V * t)
    return dict(T=T, collisions=int(state.n_collisions), time=t,
                collision_frequency_sheardiff_units=omega,
                collision_frequency_peer_units=omega * 2.0 / math.sqrt(T),
                reduced_pressure=8.0 * P / T, max_overlap=float(state.max_overlap))


def run_engine(params, state0, t_run, repeat, log=print) -> dict:
    from sheardiff.sim import engine

    w0 = time.perf_counter()
    engine.advance(state0, params, 1)  # numba compile / cache load, not timed
    warm_s = time.perf_counter() - w0
    n_steps = max(1, int(math.ceil(t_run / state0.dt)))
    walls, cpus, last = [], [], None
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        last = engine.advance(state0, params, n_steps)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    phys = engine_physics(last, params, n_steps * state0.dt)
    best = min(walls)
    log(f"  engine: dt = {state0.dt:.4g}, {n_steps} steps, {phys['collisions']} collisions "
        f"({2 * phys['collisions'] / params.N:.1f} per particle), best of {repeat}: {best:.3f} s wall")
    return dict(dt=state0.dt, steps=n_steps, warm_s=warm_s, wall_s=walls, cpu_s=cpus, best_wall_s=best,
                best_cpu_s=min(cpus), us_per_collision=1e6 * best / phys["collisions"],
                us_per_collision_cpu=1e6 * min(cpus) / phys["collisions"], n_rebuilds=int(last.n_rebuilds),
                **phys)


def _simulate_summary(summary: dict, N: int) -> dict:
    T = float(summary["T"])
    omega = float(summary["collision_frequency"])
    total_coll_est = 0.5 * N * omega * float(summary["time"])
    return dict(T=T, collisions_averaging=int(summary["n_collisions"]),
                collisions_total_estimated=total_coll_est, time=float(summary["time"]),
                collision_frequency_peer_units=omega * 2.0 / math.sqrt(T),
                reduced_pressure=8.0 * float(summary["pressure"]) / T)


def run_simulate(N, phi, L, seed, cpp, repeat, log=print) -> dict:
    import sheardiff

    kw = dict(phi=phi, L=L, shear_rate=0.0, tau_p=math.inf, T0=1.0, seed=seed, collisions_per_particle=cpp)
    walls, caught, res = [], [], None
    for _ in range(repeat):
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            w0 = time.perf_counter()
            res = sheardiff.simulate(**kw)
            walls.append(time.perf_counter() - w0)
        caught = sorted({str(x.message) for x in w if "nopython" not in str(x.message)})
    out = _simulate_summary(res.summary(), N)
    best = min(walls)
    out.update(wall_s=walls, best_wall_s=best, warnings=caught,
               us_per_collision_total=1e6 * best / out["collisions_total_estimated"],
               us_per_collision_averaging=1e6 * best / out["collisions_averaging"],
               t_steady=float(res.diagnostics.get("t_steady", float("nan"))) if hasattr(res, "diagnostics") else None)
    log(f"  simulate(): {best:.2f} s wall (best of {repeat}), total time {out['time']:.4g}, "
        f"{out['collisions_averaging']} collisions in the averaging window")
    return out


def run_cli(N, phi, L, seed, cpp, workdir, log=print) -> dict:
    import sheardiff

    jpath = os.path.join(workdir, "cli_summary.json")
    if os.path.exists(jpath):
        os.remove(jpath)
    src = os.path.dirname(os.path.dirname(os.path.abspath(sheardiff.__file__)))
    env = dict(os.environ)
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    cmd = [sys.executable, "-c", "import sys; from sheardiff.cli import main; sys.exit(main())",
           "simulate", "--shear-rate", "0", "--tau-p", "inf", "--T0", "1", "--phi", repr(phi),
           "--L", repr(L), "--seed", str(seed), "--collisions-per-particle", repr(float(cpp)),
           "--quiet", "--json", jpath]
    w0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - w0
    if res.returncode != 0:
        raise RuntimeError(f"CLI failed ({res.returncode}): {res.stderr[-2000:]}")
    with open(jpath) as fh:
        summary = json.load(fh)
    out = _simulate_summary(summary, N)
    out.update(wall_s=wall, command="sheardiff " + " ".join(cmd[3:]),
               us_per_collision_total=1e6 * wall / out["collisions_total_estimated"])
    log(f"  CLI `sheardiff simulate`: {wall:.2f} s wall (whole process)")
    return out


# ----------------------------------------------------------------------------- main
def rel(a, b):
    return (a - b) / b if b else float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, default=4000, help="number of spheres")
    ap.add_argument("--phi", type=float, default=0.30, help="volume fraction")
    ap.add_argument("--collisions-per-particle", type=float, default=100.0,
                    help="length of the timed runs, in collisions per particle (Enskog estimate)")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs of each code; best is reported")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--equilibrate", type=float, default=0.0,
                    help="extra engine collisions per particle before writing the configuration")
    ap.add_argument("--tolerance", type=float, default=0.02, help="relative tolerance of the physics check")
    ap.add_argument("--peer-src", default=None, help="folder with mdSingle.c (default: shared/peers/edmd/Single)")
    ap.add_argument("--build-dir", default=None, help=f"default {DEFAULT_BUILD}")
    ap.add_argument("--cflags", default=None, help="gcc flags (default: CFLAGS of the peer's Makefile)")
    ap.add_argument("--no-simulate", action="store_true", help="skip the whole sheardiff.simulate() run")
    ap.add_argument("--no-cli", action="store_true", help="skip the `sheardiff simulate` CLI run")
    ap.add_argument("--json", default=None, metavar="OUT", help="write all measurements as JSON")
    args = ap.parse_args(argv)

    if shutil.which("gcc") is None:
        print("SKIP: edmd peer benchmark needs gcc to compile the peer (not found on PATH)")
        return 0
    src = find_peer(args.peer_src)
    if src is None:
        print("SKIP: edmd peer source (mdSingle.c) not found; pass --peer-src or set EDMD_PEER_SRC")
        return 0
    try:
        from sheardiff.sim import engine  # noqa: F401
    except Exception as exc:
        print(f"SKIP: sheardiff engine not importable ({exc.__class__.__name__}: {exc})")
        return 0

    N, phi, cpp = args.N, args.phi, args.collisions_per_particle
    L = box_side(N, phi)
    build_dir = os.path.abspath(args.build_dir or DEFAULT_BUILD)
    os.makedirs(build_dir, exist_ok=True)
    cflags = args.cflags or makefile_cflags(os.path.join(src, "Makefile"))
    omega_est = enskog_frequency_peer_units(phi)
    t_peer = cpp / omega_est                      # peer time units
    print(f"EDMD peer benchmark: N = {N}, phi = {phi}, L = {L:.6g} a = {L / 2:.6g} sigma, "
          f"{cpp:g} collisions/particle (Enskog: t = {t_peer:.4g} tau); load average {os.getloadavg()}")
    print(f"  peer source {src}; build in {build_dir}; gcc {cflags}")

    params, state0, init_s = engine_state(N, phi, L, args.seed, args.equilibrate)
    sph = os.path.join(build_dir, "init.sph")
    write_sph(sph, state0.x, L)
    print(f"  initial configuration: sheardiff engine.init ({init_s:.1f} s) -> {sph}")

    results = dict(benchmark="Smallenburg EDMD (Single) vs sheardiff engine, equilibrium hard spheres",
                   started_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                   host=dict(machine=platform.machine(), cpus=os.cpu_count(), python=platform.python_version(),
                             loadavg_at_start=os.getloadavg()),
                   arguments=vars(args), N=N, phi=phi, L_a=L, L_sigma=L / 2, peer_source=src, cflags=cflags,
                   enskog_frequency_peer_units=omega_est, cs_reduced_pressure=cs_reduced_pressure(phi))

    # ---- peer
    write_every = t_peer / 50.0
    exe = build_peer(src, build_dir, "run", t_peer, write_every, args.seed, cflags)
    exe0 = build_peer(src, build_dir, "startup", 0.0, 1.0, args.seed, cflags)
    start = min(run_peer(exe0, sph)["wall_s"] for _ in range(max(1, args.repeat)))
    runs = [run_peer(exe, sph) for _ in range(max(1, args.repeat))]
    best = min(runs, key=lambda r: r["wall_s"])
    nc = best["collisions"]
    peer = dict(maxtime=t_peer, writeinterval=write_every, wall_s=[r["wall_s"] for r in runs],
                cpu_s=[r["cpu_s"] for r in runs], best_wall_s=best["wall_s"], startup_wall_s=start,
                collisions=nc, time=best["time"], T=best["T"], phi=best["phi"],
                reduced_pressure=best["pressure"],
                collision_frequency_peer_units=2.0 * nc / (N * best["time"]),
                us_per_collision=1e6 * best["wall_s"] / nc,
                us_per_collision_without_startup=1e6 * max(best["wall_s"] - start, 0.0) / nc,
                us_per_collision_cpu=1e6 * min(r["cpu_s"] for r in runs) / nc)
    results["peer"] = peer
    print(f"  peer: {nc} collisions ({2 * nc / N:.1f} per particle) in t = {best['time']:.4g} tau, "
          f"best of {args.repeat}: {best['wall_s']:.3f} s wall (start-up {start:.3f} s)")

    # ---- engine, same system, same simulated time (t_sd = t_peer * sigma/sqrt(T) = 2 t_peer at T = 1)
    eng = run_engine(params, state0, 2.0 * t_peer, max(1, args.repeat))
    results["engine"] = eng
    sim = cli = None
    if not args.no_simulate:
        sim = run_simulate(N, phi, L, args.seed, cpp, max(1, args.repeat))
        results["simulate"] = sim
    if not args.no_cli:
        cli = run_cli(N, phi, L, args.seed, cpp, build_dir)
        results["cli"] = cli
    results["loadavg_at_end"] = os.getloadavg()

    # ---- report
    print("\nwall microseconds per collision (best of --repeat; lower is faster):")
    print(f"  peer EDMD Single (whole process)          {peer['us_per_collision']:9.4f}")
    print(f"  peer EDMD Single (minus start-up)         {peer['us_per_collision_without_startup']:9.4f}")
    print(f"  sheardiff engine.advance (simulation)     {eng['us_per_collision']:9.4f}")
    ratios = dict(engine_over_peer=eng["us_per_collision"] / peer["us_per_collision"],
                  engine_over_peer_without_startup=(eng["us_per_collision"] / peer["us_per_collision_without_startup"]
                                                    if peer["us_per_collision_without_startup"] > 0 else float("nan")))
    if sim:
        print(f"  sheardiff.simulate() (all collisions)     {sim['us_per_collision_total']:9.4f}")
        ratios["simulate_over_peer"] = sim["us_per_collision_total"] / peer["us_per_collision"]
    if cli:
        print(f"  `sheardiff simulate` CLI (whole process)  {cli['us_per_collision_total']:9.4f}")
        ratios["cli_over_peer"] = cli["us_per_collision_total"] / peer["us_per_collision"]
    print("ratios (sheardiff / peer, per collision): " + ", ".join(f"{k} = {v:.3g}" for k, v in ratios.items()))
    results["ratios_per_collision"] = ratios

    print("\nphysics (peer units: sigma, sqrt(m sigma^2/kT)); reference Enskog omega = "
          f"{omega_est:.5g}, Carnahan-Starling P* = {cs_reduced_pressure(phi):.5g}:")
    rows = [("peer", peer), ("engine", eng)] + ([("simulate()", sim)] if sim else []) + ([("CLI", cli)] if cli else [])
    checks, ok = {}, True
    for name, d in rows:
        print(f"  {name:11s} T = {d['T']:.6f}  omega = {d['collision_frequency_peer_units']:.5g}  "
              f"P* = {d['reduced_pressure']:.5g}")
    for name, d in rows[1:]:
        dw = rel(d["collision_frequency_peer_units"], peer["collision_frequency_peer_units"])
        dp = rel(d["reduced_pressure"], peer["reduced_pressure"])
        good = abs(dw) <= args.tolerance and abs(dp) <= args.tolerance
        ok = ok and good
        checks[name] = dict(rel_diff_collision_frequency=dw, rel_diff_reduced_pressure=dp, within_tolerance=good)
        print(f"  {name} vs peer: omega {dw:+.3%}, P* {dp:+.3%}  -> {'OK' if good else 'DIFFER'} "
              f"(tolerance {args.tolerance:.0%})")
    results["physics_check"] = dict(tolerance=args.tolerance, all_within=ok, **checks)
    print(f"PHYSICS {'AGREE' if ok else 'DISAGREE'} within {args.tolerance:.0%}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2, default=float)
        print(f"wrote {args.json}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
