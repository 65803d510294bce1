"""The engine's equilibrium self-diffusion against published hard-sphere molecular dynamics.

Elastic hard spheres without drag or shear (T0 = 1), N ~ 1000: the MSD's D over Enskog's
``a sqrt(pi T)/(8 phi g_CS)`` must match Speedy's (1987) fit of the published MD (Alder, Gass &
Wainwright 1970; Erpenbeck & Wood 1991), ``sheardiff.theory.correlated_motion_factor``, within
3 standard errors plus 3 % (the fit's own scatter and the finite-size effect: a Yeh-Hummer
estimate of ``D_inf - D_N`` is a few per cent of D_E at these N; docs/theory.md, section 5b).
The standard error is the run's own error of D doubled: one run's error understates the
seed-to-seed scatter (phi 0.2, L 28, seeds 3-5, two shell widths each: ratios 1.182-1.278, a
standard deviation of 0.037 against errors of 0.014-0.020).
About 5-8 s per density."""
import math

import numpy as np
import pytest

import sheardiff
from sheardiff.theory import correlated_motion_factor, g0

pytestmark = pytest.mark.filterwarnings("ignore:nopython is set for njit:RuntimeWarning")


@pytest.mark.parametrize("phi, L", [(0.1, 34.0), (0.2, 28.0), (0.3, 24.0)])
def test_equilibrium_self_diffusion_matches_published_hard_sphere_md(phi, L):
    r = sheardiff.simulate(tau_p=math.inf, shear_rate=0.0, T0=1.0, phi=phi, L=L, collisions_per_particle=300,
                           seed=3)
    s = r.summary()
    assert r.diagnostics["diffusive"] and 900 < s["N"] < 1100
    D_enskog = math.sqrt(math.pi * s["T"]) / (8 * s["phi"] * float(g0(s["phi"], "carnahan-starling")))
    ratio = np.trace(np.asarray(s["D"])) / 3 / D_enskog
    err = 2.0 * math.sqrt(np.sum(np.diag(np.asarray(s["D_err"])) ** 2)) / 3 / D_enskog  # see above
    expected = float(correlated_motion_factor(s["phi"]))
    assert abs(ratio - expected) < 3 * err + 0.03, (ratio, err, expected)
    # and it is not Enskog at phi >= 0.2 (the correlated-motion excess is resolved)
    if phi >= 0.2:
        assert ratio > 1.08
    # the summary's Eq. (9) at gamma = 0 is Enskog's (3/2) T tau_c with the measured tau_c (the
    # engine's collision rate is Enskog's to < 1 %), its dense correction C D_E
    assert np.diag(s["D_eq9"]) == pytest.approx(3 * [D_enskog], rel=0.02)
    assert np.diag(s["D_eq9_corrected"]) == pytest.approx(3 * [expected * D_enskog], rel=0.02)
    # isotropic; the whole Green-Kubo tensor is symmetric at equilibrium (no shear)
    G, G_err = np.asarray(s["D_green_kubo"]), np.asarray(s["D_green_kubo_full_err"])
    assert np.all(np.abs(G - G.T) < 4 * np.hypot(G_err, G_err.T) + 1e-12)
