"""Vectorised theory curves over (St, phi) for the figures, and ``predict`` for the CLI.

Units ``a = gamma = 1``. ``curves`` evaluates the same closed forms as the scalar
:func:`ignited` / :func:`quenched` on whole grids at once (batched quartic roots).
"""
from __future__ import annotations

import numpy as np

from .dense import diffusion_corrected
from .diffusion import D_iso, diffusion_pure_shear
from .g0 import g0 as _g0
from .ignited import _check_inputs, ignited, ignited_arrays
from .quenched import quenched, quenched_stress
from .timescales import tau_c_ignited, tau_c_quenched, tau_c_quenched_derived

N_BRANCH = 3
#: The self-diffusion closures: the paper's Eq. (9) and its dense correction (:mod:`.dense`).
DIFFUSION_MODELS = ("eq9", "corrected")


def effective_stokes(St, R_diss=1.0):
    """``St / R_diss``: the Stokes number with the hydrodynamic dissipation factor of Sangani et al.
    (J. Fluid Mech. 313, 309 (1996); the paper's section II), ``R_diss >= 1`` a number. [-]

    Parameters
    ----------
    St : Stokes number ``tau_p gamma``. [-]
    R_diss : viscous-dissipation factor, finite and > 0 (1 = Stokes drag alone). [-]
    """
    R = np.asarray(R_diss, dtype=float)
    if not (np.all(np.isfinite(R)) and np.all(R > 0)):
        from sheardiff.params import ParameterError

        raise ParameterError(f"R_diss must be a finite number > 0; got {R_diss}")
    return np.asarray(St, dtype=float) / R


def _check_diffusion(diffusion):
    if diffusion not in DIFFUSION_MODELS:
        from sheardiff.params import ParameterError

        raise ParameterError(f"diffusion must be one of {', '.join(DIFFUSION_MODELS)}; got {diffusion!r}")


def curves(St, phi, e: float = 1.0, g0_model: str = "lun-savage", diffusion: str = "eq9",
           R_diss: float = 1.0) -> xr.Dataset:
    """Ignited branches and quenched state on the grid ``St x phi`` (``a = gamma = 1``).

    Parameters
    ----------
    St : 1-D array of Stokes numbers (finite, > 0). [-]
    phi : 1-D array of volume fractions in ``(0, 0.64)``. [-]
    e : normal restitution coefficient. [-]
    g0_model : pair-distribution model.
    diffusion : ``"eq9"`` (default: ``D`` is the paper's Eq. (9)) or ``"corrected"`` (``D`` is the
        dense correction of :mod:`sheardiff.theory.dense`); both are always given as ``D_eq9``
        and ``D_corrected`` (and ``quenched_D_eq9``, ``quenched_D_corrected``).
    R_diss : hydrodynamic dissipation factor; the theory runs at ``St/R_diss`` (coordinate ``St``
        keeps the given values). [-]

    Returns
    -------
    Dataset with dims ``St, phi, branch`` (3, highest ``T`` first, NaN where absent), ``i, j``;
    ignited vars ``T, T_ij, tau_c, tau_p_over_tau_c, D, D_iso, stable``; quenched vars
    ``quenched_T, quenched_T_ij, quenched_tau_c, quenched_tau_p_over_tau_c, quenched_D,
    quenched_D_iso`` and ``quenched_tau_c_derived`` (first-principles shear count with g0).
    """
    St_given = np.atleast_1d(np.asarray(St, dtype=float))
    phi = np.atleast_1d(np.asarray(phi, dtype=float))
    _check_inputs(St_given, phi, e)
    _check_diffusion(diffusion)
    St = np.atleast_1d(effective_stokes(St_given, R_diss))
    S2 = St[:, None]
    P2 = phi[None, :]
    Tij, stable = ignited_arrays(S2, P2, e, g0_model, N_BRANCH)          # (nS, nphi, nb, 3, 3)
    T = np.trace(Tij, axis1=-2, axis2=-1) / 3.0
    S3, P3 = S2[..., None], P2[..., None]
    with np.errstate(invalid="ignore", divide="ignore"):
        tc = tau_c_ignited(np.broadcast_to(P3, T.shape), T, g0_model)
        D = diffusion_pure_shear(Tij, tc, S3, P3, e, 1.0, g0_model)
        Dc = diffusion_corrected(Tij, tc, S3, P3, e, 1.0, g0_model)
        Di = D_iso(T, tc, S3, e)
    qT = quenched_stress(S2, P2, e, g0_model)
    qTs = np.trace(qT, axis1=-2, axis2=-1) / 3.0
    qtc = np.broadcast_to(tau_c_quenched(P2, 1.0), qTs.shape)
    qD = diffusion_pure_shear(qT, qtc, S2, P2, e, 1.0, g0_model)
    qDc = diffusion_corrected(qT, qtc, S2, P2, e, 1.0, g0_model)
    pick = (lambda eq9, corr: corr) if diffusion == "corrected" else (lambda eq9, corr: eq9)
    ij = ("i", "j")
    import xarray as xr  # (here, not at import: a simulation imports the theory, never the curves)

    ds = xr.Dataset(
        {
            "T": (("St", "phi", "branch"), T),
            "T_ij": (("St", "phi", "branch") + ij, Tij),
            "tau_c": (("St", "phi", "branch"), tc),
            "tau_p_over_tau_c": (("St", "phi", "branch"), S3 / tc),
            "D": (("St", "phi", "branch") + ij, pick(D, Dc)),
            "D_eq9": (("St", "phi", "branch") + ij, D),
            "D_corrected": (("St", "phi", "branch") + ij, Dc),
            "D_iso": (("St", "phi", "branch"), Di),
            "stable": (("St", "phi", "branch"), stable),
            "quenched_T": (("St", "phi"), qTs),
            "quenched_T_ij": (("St", "phi") + ij, qT),
            "quenched_tau_c": (("St", "phi"), np.array(qtc)),
            "quenched_tau_p_over_tau_c": (("St", "phi"), S2 / qtc),
            "quenched_tau_c_derived": (("St", "phi"),
                                       np.broadcast_to(tau_c_quenched_derived(P2, 1.0, True, g0_model), qTs.shape).copy()),
            "quenched_D": (("St", "phi") + ij, pick(qD, qDc)),
            "quenched_D_eq9": (("St", "phi") + ij, qD),
            "quenched_D_corrected": (("St", "phi") + ij, qDc),
            "quenched_D_iso": (("St", "phi"), D_iso(qTs, qtc, S2, e)),
            "g0": (("phi",), np.atleast_1d(_g0(phi, g0_model))),
        },
        coords={"St": St_given, "phi": phi, "branch": np.arange(N_BRANCH), "i": [1, 2, 3], "j": [1, 2, 3]},
        attrs={"e": float(e), "g0_model": g0_model, "diffusion": diffusion, "R_diss": float(R_diss), "units": "a = 1, gamma = 1",
               "branch_order": "decreasing T; NaN where the branch does not exist"},
    )
    return ds


THEORIES = ("paper", "anisotropic-enskog")


def _with_corrected(branch: dict, St_eff: float, phi: float, e: float, g0_model: str) -> dict:
    branch["D_corrected"] = diffusion_corrected(np.asarray(branch["T_ij"]), branch["tau_c"], St_eff, phi, e,
                                                1.0, g0_model).tolist()
    return branch


def predict(St: float, phi: float, e: float = 1.0, g0_model: str = "lun-savage", R_diss: float = 1.0,
            theory: str = "paper") -> dict:
    """All theory numbers for one ``(St, phi, e)`` as a JSON-friendly dict (CLI ``--json``).

    Keys: ``inputs`` (with ``R_diss`` and the effective ``St_effective = St/R_diss`` the theory
    runs at), ``g0``, ``tau_p`` (the effective one), ``ignited`` (list, one dict per branch,
    highest T first; each with ``D`` of Eq. (9) and ``D_corrected``, the dense correction of
    :mod:`sheardiff.theory.dense`), ``quenched`` (dict, the same keys), ``tau_c_quenched_paper``,
    ``tau_c_quenched_derived``, ``tau_c_quenched_derived_dilute`` (``a = gamma = 1``), ``theory``.
    With ``theory="anisotropic-enskog"`` also ``anisotropic_enskog``: every steady state of the
    second theory (docs/theory.md, section "Second theory"), highest T first.
    """
    if theory not in THEORIES:
        from sheardiff.params import ParameterError
        raise ParameterError(f"theory must be one of {', '.join(THEORIES)}; got {theory!r}")
    _check_inputs(St, phi, e)
    St_given, St = St, float(effective_stokes(St, R_diss))
    br = ignited(St, phi, e, g0_model)
    out = {
        "inputs": {"St": float(St_given), "phi": float(phi), "e": float(e), "g0_model": g0_model,
                   "R_diss": float(R_diss), "St_effective": St, "units": "a = 1, gamma = 1"},
        "g0": float(_g0(phi, g0_model)),
        "tau_p": float(St),
        "ignited": [_with_corrected(b.to_dict(), St, phi, e, g0_model) for b in br],
        "quenched": (_with_corrected(quenched(St, phi, e, g0_model).to_dict(), St, phi, e, g0_model)
                     if np.isfinite(St) else None),
        "tau_c_quenched_paper": float(tau_c_quenched(phi, 1.0)),
        "tau_c_quenched_derived": float(tau_c_quenched_derived(phi, 1.0, True, g0_model)),
        "tau_c_quenched_derived_dilute": float(tau_c_quenched_derived(phi, 1.0, False, g0_model)),
        "theory": theory,
    }
    if theory == "anisotropic-enskog":
        from .anisotropic_enskog import anisotropic_enskog
        out["anisotropic_enskog"] = [_with_corrected(b.to_dict(), St, phi, e, g0_model)
                                     for b in anisotropic_enskog(St, phi, e, g0_model)] if np.isfinite(St) else []
    return out
