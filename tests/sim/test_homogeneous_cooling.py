"""Homogeneous cooling (no shear, no drag, e < 1): the engine's T(t) follows Haff's law with the
Enskog cooling rate and its Sonine correction (theory/cooling.py; docs/theory.md, "Homogeneous
cooling").

Window: the test stops at ``T0/T < 10``, well before the clustering instability of the
homogeneous cooling state. The long-wavelength shear modes do not cool (momentum is conserved)
while the thermal speed does, so their share of the kinetic energy grows like ``(T0/T)/N``
(about 1 % here); density clusters grow even later. Collisions per particle ``s`` and
``T0/T`` are related by ``ln(T0/T) = s (1 - e^2)(1 + 3 a2/16)/3``.
"""

import numpy as np
import pytest

from sheardiff.free_cooling import cooling_record, haff_rate
from sheardiff.theory import cooling


def haff_fit(p, t, T, e):
    """(fitted zeta0 / Enskog zeta0, largest |T/T_Haff - 1| with the Enskog rate)."""
    zeta0 = cooling.cooling_rate(p.phi_realised, T[0], e)
    return haff_rate(t, T) / zeta0, float(np.max(np.abs(T / cooling.haff_temperature(t, T[0], zeta0) - 1.0)))


@pytest.mark.parametrize("phi", [0.1, 0.25])
def test_cooling_follows_haff_law_with_the_enskog_rate(phi):
    """e = 0.9: Enskog with its Sonine correction within 4 % (MD finds Enskog accurate here)."""
    p, t, T, _ = cooling_record(phi, 0.9, N=4000)
    ratio, worst = haff_fit(p, t, T, 0.9)
    assert ratio == pytest.approx(1.0, abs=0.04)
    # the largest deviation over the record is one trajectory's: at phi 0.25, seeds 0-3, shell widths
    # 0.3-1.2 (the same physics, chaotically different trajectories) it ranged 0.025-0.061
    assert worst < 0.07


def test_cooling_per_collision_is_one_minus_e2_over_three():
    """d ln T / ds = -(1 - e^2)(1 + 3 a2/16)/3, independent of density and of g0 (e = 0.9)."""
    _, _, T, s = cooling_record(0.2, 0.9, N=4000, seed=1)
    slope = -np.polyfit(s, np.log(T), 1)[0]
    assert slope == pytest.approx(cooling.cooling_per_collision(0.9), rel=0.03)


def test_strongly_inelastic_dense_gas_cools_slower_than_enskog():
    """e = 0.4, phi = 0.25: precollisional velocity correlations (pairs meet with less normal
    relative velocity than molecular chaos assumes) lower both the collision frequency and the
    loss per collision; the engine cools clearly slower than Enskog, while at e = 0.9 it agrees
    (the test above). The direction is what MD finds (Kawahara & Nakanishi, cond-mat/0309130);
    the band 0.7-0.9 is a regression bound around this engine's own -20 %, not a published value."""
    p, t, T, s = cooling_record(0.25, 0.4, N=4000)
    ratio, _ = haff_fit(p, t, T, 0.4)
    assert 0.7 < ratio < 0.9
    slope = -np.polyfit(s, np.log(T), 1)[0]
    assert slope < 0.93 * cooling.cooling_per_collision(0.4)
