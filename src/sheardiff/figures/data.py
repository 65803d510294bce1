"""What the figures and the report are drawn from: stored runs, theory curves, Eq. (9).

:func:`load_study` reads a results store once and returns a :class:`Study`:

- ``points``: one row per simulated (St, phi) (seeds averaged) with T, T11, tau_c,
  tau_p/tau_c, D22, D33 and their errors, plus the *a priori* Eq. (9) values computed from
  the SIMULATED ``T_ij`` and ``tau_c`` (Fig. 4-5), and the theories at the same points;
- ``theory``: ``sheardiff.theory.curves`` on a fine phi grid for every simulated St (lines);
- ``variant``: ``None`` for the paper's sizes, else the subtitle that marks a reduced study.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from sheardiff.settings import PAPER, regime
from sheardiff.store import STATUS_COMPLETE, Store, code_version

#: The paper's run sizes (section II): box side and collisions per particle. [a], [-]
PAPER_L = PAPER.L
PAPER_COLLISIONS_PER_PARTICLE = PAPER.collisions_per_particle
#: Fine phi grid of the theory lines. [-]
PHI_LINE = np.round(np.linspace(0.01, 0.35, 69), 6)


@dataclass
class Study:
    """Everything the eight figures and report.md need (see module docstring)."""

    runs: pd.DataFrame
    points: pd.DataFrame
    theory: dict
    phi_line: np.ndarray
    St_values: list
    e: float
    shear_rate: float
    variant: str | None
    store: Store
    failed: pd.DataFrame = field(default_factory=pd.DataFrame)
    notes: list = field(default_factory=list)


# --------------------------------------------------------------------------- theory adapter
def _arr(ds, name):
    """``ds[name]`` as a numpy array ordered (St, phi[, branch], then its other dims)."""
    da = ds[name]
    lead = [d for d in ("St", "phi", "branch") if d in da.dims]
    rest = [d for d in da.dims if d not in lead]
    return np.asarray(da.transpose(*lead, *rest).values, dtype=float)


def theory_tables(St, phi, e: float = 1.0) -> dict:
    """``sheardiff.theory.curves(St, phi, e)`` as plain arrays.

    Keys (shape): ``ignited_<q>`` (nSt, nphi, nbranch) and ``quenched_<q>`` (nSt, nphi) for
    q in T, T11, aniso (= (T11 - T)/T), tau_c, ratio (= tau_p/tau_c), D22, D33, D_iso, and
    D22_corrected, D33_corrected (the dense correction, ``theory.diffusion_corrected``);
    ``derived_tau_c`` (nphi) the first-principles shear-encounter time
    (``theory.tau_c_quenched_derived``) and ``paper_quenched_tau_c`` (nphi) = pi/(16 phi gamma).
    NaN wherever a branch does not exist.
    """
    from sheardiff import theory

    St = np.atleast_1d(np.asarray(St, float))
    phi = np.atleast_1d(np.asarray(phi, float))
    ds = theory.curves(St, phi, e)
    out = {}
    for prefix, src in (("ignited", ""), ("quenched", "quenched_")):
        T = _arr(ds, src + "T")
        Tij = _arr(ds, src + "T_ij")
        D = _arr(ds, src + "D")
        out[f"{prefix}_T"] = T
        out[f"{prefix}_T11"] = Tij[..., 0, 0]
        with np.errstate(invalid="ignore", divide="ignore"):
            out[f"{prefix}_aniso"] = (Tij[..., 0, 0] - T) / T
        out[f"{prefix}_tau_c"] = _arr(ds, src + "tau_c")
        out[f"{prefix}_ratio"] = _arr(ds, src + "tau_p_over_tau_c")
        out[f"{prefix}_D22"] = D[..., 1, 1]
        out[f"{prefix}_D33"] = D[..., 2, 2]
        Dc = _arr(ds, src + "D_corrected")
        out[f"{prefix}_D22_corrected"] = Dc[..., 1, 1]
        out[f"{prefix}_D33_corrected"] = Dc[..., 2, 2]
        out[f"{prefix}_D_iso"] = _arr(ds, src + "D_iso")
    out["paper_quenched_tau_c"] = np.asarray(theory.tau_c_quenched(phi), float)
    if "quenched_tau_c_derived" in ds:
        out["derived_tau_c"] = _arr(ds, "quenched_tau_c_derived")[0]
    else:
        out["derived_tau_c"] = np.asarray(theory.tau_c_quenched_derived(phi), float)
    return out


def pick_regime(ignited_ratio, ignited_T) -> tuple[str, int | None]:
    """The theory branch used at one (St, phi): :func:`sheardiff.settings.regime`, the same rule
    as ``theory.a_priori_tau_c``. Returns ``(regime, branch index or None)``."""
    return regime(ignited_ratio, ignited_T)


# --------------------------------------------------------------------------- simulations
def number_of(row, name, default=np.nan) -> float:
    """``row[name]`` of a store row as a float, ``default`` where missing or not a number."""
    try:
        return float(row.get(name, default))
    except (TypeError, ValueError):
        return default


def temperature_error(row) -> float:
    """Standard error of a run's T from its store row: the blocking of the series ``T(t)``
    (``T_err``, since 0.6.6); for runs from before it the components' blocking errors as if they
    were independent, ``sqrt(sum_k T_ij_err_kk^2) / 3`` (too small by up to ``sqrt 3``: the
    components fluctuate together). [(gamma a)^2]"""
    T_err = number_of(row, "T_err")
    if np.isfinite(T_err):
        return T_err
    errs = [number_of(row, f"T_ij_err_{k}{k}") for k in (1, 2, 3)]
    return math.sqrt(sum(e * e for e in errs if np.isfinite(e))) / 3.0


def _summary_errors(row) -> dict:
    def g(name):
        return number_of(row, name)

    T = g("T")
    T11 = g("T_ij_11")
    T_err = temperature_error(row)
    n_coll = g("n_collisions")
    return {"T": T, "T_err": T_err, "T11": T11, "T11_err": g("T_ij_err_11"),
            "tau_c": g("tau_c"), "tau_c_err": g("tau_c") / math.sqrt(n_coll) if n_coll and n_coll > 0 else np.nan,
            "D11": g("D_11"), "D11_err": g("D_err_11"), "D22": g("D_22"), "D22_err": g("D_err_22"),
            "D33": g("D_33"), "D33_err": g("D_err_33")}


#: Summary keys of the non-symmetric Green-Kubo tensor ``D_ij = int_0^inf <C_i(t) C_j(0)> dt``
#: (the convention of Eq. (8), ``A_ik D_kj = T_ij``), in the order :func:`green_kubo_tensor` tries them.
GREEN_KUBO_KEYS = ("D_green_kubo_full", "D_green_kubo")
#: Keys of its standard error, same order (``D_green_kubo_err``: particle-group error of the
#: symmetric part, the stand-in where no error of the full tensor is stored).
GREEN_KUBO_ERR_KEYS = ("D_green_kubo_full_err", "D_green_kubo_err")


def _stored_tensor(row, name):
    """``name`` as a (3, 3) array from a summary dict (nested lists) or a catalog row
    (``name_ij`` columns); ``None`` when absent or all NaN."""
    v = row.get(name, None)
    if v is not None and not isinstance(v, (str, float, int)):
        arr = np.asarray(v, dtype=float)
        if arr.shape == (3, 3) and np.isfinite(arr).any():
            return arr
    cells = [[row.get(f"{name}_{i}{j}", None) for j in (1, 2, 3)] for i in (1, 2, 3)]
    if any(c is None for r in cells for c in r):
        return None
    try:
        arr = np.array(cells, dtype=float)
    except (TypeError, ValueError):
        return None
    return arr if np.isfinite(arr).any() else None


def green_kubo_tensor(row) -> tuple[np.ndarray, np.ndarray]:
    """The run's non-symmetric Green-Kubo tensor and its standard error, ``(D, D_err)`` (3, 3),
    from a catalog row or a summary dict: ``D_green_kubo_full`` if stored, else ``D_green_kubo``
    (the name of the non-symmetric tensor once the symmetric one moves to ``D_green_kubo_sym``).
    NaN where neither is stored. [gamma a^2]"""
    D = next((t for t in (_stored_tensor(row, k) for k in GREEN_KUBO_KEYS) if t is not None), None)
    err = next((t for t in (_stored_tensor(row, k) for k in GREEN_KUBO_ERR_KEYS) if t is not None), None)
    nan = np.full((3, 3), np.nan)
    return (nan if D is None else D), (nan.copy() if err is None else err)


def _combine(values, errors):
    """Mean over seeds; error = max(propagated, standard error of the mean)."""
    v = np.asarray(values, float)
    e = np.asarray(errors, float)
    ok = np.isfinite(v)
    if not ok.any():
        return np.nan, np.nan
    v, e = v[ok], e[ok]
    n = v.size
    prop = math.sqrt(np.nansum(e**2)) / n if np.isfinite(e).any() else np.nan
    sem = float(np.std(v, ddof=1) / math.sqrt(n)) if n > 1 else np.nan
    err = np.nanmax([prop, sem]) if np.isfinite([prop, sem]).any() else np.nan
    return float(v.mean()), float(err)


def current_complete_runs(df: pd.DataFrame) -> tuple[pd.DataFrame, list]:
    """``(runs, notes)``: the complete runs of a catalog, those of the current code version only
    where there are any (``notes`` say how many of other versions were ignored)."""
    notes = []
    runs = df[df["status"] == STATUS_COMPLETE].copy() if "status" in df else df.iloc[0:0]
    if runs.empty:
        return runs, notes
    if "code_version" in runs and (runs["code_version"].astype(str) == code_version()).any():
        old = (runs["code_version"].astype(str) != code_version()).sum()
        if old:
            notes.append(f"{old} run(s) of other code versions ignored")
        runs = runs[runs["code_version"].astype(str) == code_version()]
    return runs, notes


def select_runs(df: pd.DataFrame, L=None, collisions_per_particle=None) -> tuple[pd.DataFrame, list]:
    """Complete runs of the current code version and of one study size (L, collisions).

    Without ``L``/``collisions_per_particle`` the largest size in the store is used.
    """
    runs, notes = current_complete_runs(df)
    if runs.empty:
        return runs, notes
    for col, want in (("L", L), ("collisions_per_particle", collisions_per_particle)):
        vals = sorted(runs[col].astype(float).unique())
        pick = float(want) if want is not None else vals[-1]
        if len(vals) > 1 or want is not None:
            dropped = (runs[col].astype(float) != pick).sum()
            if dropped:
                notes.append(f"{dropped} run(s) with {col} != {pick:g} ignored")
        runs = runs[np.isclose(runs[col].astype(float), pick)]
    return runs, notes


def aggregate(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (St, phi): seed means and errors of the simulated observables."""
    rows = []
    for (St, phi), grp in runs.groupby(["St", "phi"], sort=True):
        per = [_summary_errors(r) for _, r in grp.iterrows()]
        row = {"St": float(St), "phi": float(phi), "n_seeds": len(grp),
               "phi_realised": float(grp["phi_realised"].astype(float).mean()) if "phi_realised" in grp else phi,
               "N": int(grp["N"].iloc[0]) if "N" in grp else -1,
               "keys": ",".join(grp["key"].astype(str))}
        for q in ("T", "T11", "tau_c", "D11", "D22", "D33"):
            row[q], row[f"{q}_err"] = _combine([p[q] for p in per], [p[f"{q}_err"] for p in per])
        T_ij = np.array([[[float(r.get(f"T_ij_{i}{j}", np.nan)) for j in (1, 2, 3)] for i in (1, 2, 3)]
                         for _, r in grp.iterrows()]).mean(axis=0)
        row["T_ij"] = json.dumps(T_ij.tolist())
        for q in ("tau_encounter", "collisions_per_encounter"):  # absent in stores before 0.5.0: nan
            vals = pd.to_numeric(grp[q], errors="coerce") if q in grp else pd.Series([np.nan])
            row[q] = float(vals.mean()) if vals.notna().any() else np.nan
        rows.append(row)
    pts = pd.DataFrame(rows)
    if pts.empty:
        return pts
    shear = runs["shear_rate"].astype(float).iloc[0] if "shear_rate" in runs else 1.0
    pts["tau_p"] = pts["St"] / shear
    pts["ratio"] = pts["tau_p"] / pts["tau_c"]
    pts["ratio_err"] = pts["ratio"] * pts["tau_c_err"] / pts["tau_c"]
    pts["aniso"] = (pts["T11"] - pts["T"]) / pts["T"]
    pts["aniso_err"] = np.abs(pts["aniso"]) * np.hypot(pts["T11_err"] / pts["T11"], pts["T_err"] / pts["T"])
    return pts


def add_a_priori(pts: pd.DataFrame, e: float, shear_rate: float) -> pd.DataFrame:
    """Eq. (9) with the SIMULATED T_ij and tau_c (the paper's a priori test, Fig. 4-5): columns
    ``apriori_Dkk`` and, with the dense correlated-motion correction (``theory.diffusion_corrected``,
    docs/theory.md section 5b), ``corrected_Dkk``, kk = 11, 22, 33."""
    from sheardiff.theory import diffusion_corrected, diffusion_pure_shear

    if pts.empty:
        return pts
    T_ij = np.array([json.loads(s) for s in pts["T_ij"]])
    D = diffusion_pure_shear(T_ij, pts["tau_c"].to_numpy(float), pts["tau_p"].to_numpy(float),
                             pts["phi_realised"].to_numpy(float), e, shear_rate)
    pts = pts.copy()
    Dc = diffusion_corrected(T_ij, pts["tau_c"].to_numpy(float), pts["tau_p"].to_numpy(float),
                             pts["phi_realised"].to_numpy(float), e, shear_rate)
    for k in range(3):
        pts[f"apriori_D{k + 1}{k + 1}"] = D[:, k, k]
        pts[f"corrected_D{k + 1}{k + 1}"] = Dc[:, k, k]
    return pts


def add_theory_at_points(pts: pd.DataFrame, e: float) -> pd.DataFrame:
    """Ignited (picked branch) and quenched theory at each simulated point, and the regime."""
    if pts.empty:
        return pts
    pts = pts.copy()
    cols = {}
    for _, r in pts.iterrows():
        tab = theory_tables([r["St"]], [r["phi_realised"]], e)
        regime, b = pick_regime(tab["ignited_ratio"][0, 0], tab["ignited_T"][0, 0])
        rec = {"regime": regime}
        for q in ("T", "aniso", "ratio", "D22", "D33", "D_iso", "tau_c"):
            rec[f"ignited_{q}"] = float(tab[f"ignited_{q}"][0, 0, b]) if b is not None else _hottest(tab, q)
            rec[f"quenched_{q}"] = float(tab[f"quenched_{q}"][0, 0])
            rec[f"theory_{q}"] = rec[f"ignited_{q}"] if regime == "ignited" else rec[f"quenched_{q}"]
        for k, v in rec.items():
            cols.setdefault(k, []).append(v)
    for k, v in cols.items():
        pts[k] = v
    return pts


def _hottest(tab, q):
    T = tab["ignited_T"][0, 0]
    if not np.isfinite(T).any():
        return np.nan
    return float(tab[f"ignited_{q}"][0, 0, int(np.nanargmax(T))])


def variant_of(runs: pd.DataFrame, force_quick: bool = False) -> str | None:
    """Subtitle marking a reduced study (``None`` at the paper's sizes unless forced)."""
    if runs.empty:
        return "quick variant: no runs" if force_quick else None
    L = sorted(runs["L"].astype(float).unique())
    cpp = sorted(runs["collisions_per_particle"].astype(float).unique())
    seeds = int(runs.groupby(["St", "phi"]).size().max())
    reduced = any(v != PAPER_L for v in L) or any(c < PAPER_COLLISIONS_PER_PARTICLE for c in cpp)
    if not (reduced or force_quick):
        return None
    Ls = "/".join(f"{v:g}" for v in L)
    Ns = ""
    if "N" in runs:
        Ns = f", N = {int(runs['N'].min())}-{int(runs['N'].max())}"
    cs = "/".join(f"{c:g}" for c in cpp)
    return (f"quick variant: L = {Ls} a{Ns}, {cs} collisions/particle, {seeds} seed(s)"
            f" (paper: L = {PAPER_L:g} a, {PAPER_COLLISIONS_PER_PARTICLE:g})")


def load_study(store_path, L=None, collisions_per_particle=None, force_quick: bool = False) -> Study:
    """Read a store and prepare everything the figures and report use."""
    store = Store(store_path)
    df = store.catalog()
    runs, notes = select_runs(df, L, collisions_per_particle)
    failed = df[df["status"] != STATUS_COMPLETE] if "status" in df else df.iloc[0:0]
    e = float(runs["e"].astype(float).iloc[0]) if not runs.empty else 1.0
    if not runs.empty and runs["e"].astype(float).nunique() > 1:
        notes.append("several e in the store; figures use e = %g" % e)
        runs = runs[np.isclose(runs["e"].astype(float), e)]
    shear = float(runs["shear_rate"].astype(float).iloc[0]) if not runs.empty and "shear_rate" in runs else 1.0
    pts = aggregate(runs)
    pts = add_a_priori(pts, e, shear)
    pts = add_theory_at_points(pts, e)
    St_values = sorted(pts["St"].unique(), reverse=True) if not pts.empty else []
    theory = theory_tables(St_values, PHI_LINE, e) if St_values else {}
    return Study(runs=runs, points=pts, theory=theory, phi_line=PHI_LINE, St_values=[float(s) for s in St_values],
                 e=e, shear_rate=shear, variant=variant_of(runs, force_quick), store=store, failed=failed,
                 notes=notes)


def msd_curves(study: Study, St: float, phis) -> list[dict]:
    """Stored MSD ``<[x2(t)-x2(0)]^2>`` curves at ``St`` for the simulated phi nearest ``phis``.

    Returns one dict per phi found: ``phi``, ``lag`` [1/gamma], ``msd22`` [a^2] (seed mean).
    """
    runs = study.runs[np.isclose(study.runs["St"].astype(float), St)]
    if runs.empty:
        return []
    available = np.array(sorted(runs["phi"].astype(float).unique()))
    out, used = [], set()
    for target in phis:
        phi = float(available[np.argmin(np.abs(available - target))])
        if phi in used:
            continue
        used.add(phi)
        curves = []
        for key in runs[np.isclose(runs["phi"].astype(float), phi)]["key"]:
            ds = study.store.load(key)
            msd = ds["msd"]
            i_dim, j_dim = [d for d in msd.dims if d != "lag"]
            m22 = msd.isel({i_dim: 1, j_dim: 1}).values.astype(float)
            curves.append((ds["lag"].values.astype(float), m22))
        lag = curves[0][0]
        same = [c for l_, c in curves if l_.shape == lag.shape and np.allclose(l_, lag)]
        out.append({"phi": phi, "lag": lag, "msd22": np.mean(same, axis=0), "n_seeds": len(same)})
    return out
