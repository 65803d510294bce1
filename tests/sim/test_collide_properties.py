"""Property-based tests (hypothesis) of the binary collision rule and the exact contact time.

For random unit vectors ``k``, velocities, Lees-Edwards velocity shifts and ``e`` in (0, 1]:
momentum is conserved, the kinetic energy of the image pair drops by exactly
``(1 - e^2)/4 (g.k)^2`` (m = 1), the normal relative velocity is reversed and scaled by ``e``,
the tangential one is unchanged, and receding pairs are untouched. ``contact_time`` returns the
first root of ``|r + g t| = 2a``, checked against the closed-approach geometry and a brute-force
scan of the path. Deadlines are off: the first call of a numba kernel compiles it.
"""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sheardiff.sim.collide import CONTACT, collide, contact_time

PROPS = settings(max_examples=200, deadline=None)


def _float(lo, hi):
    return st.floats(min_value=lo, max_value=hi, allow_nan=False, allow_infinity=False)


def _vec(lo, hi):
    return st.tuples(_float(lo, hi), _float(lo, hi), _float(lo, hi)).map(np.array)


unit_vectors = _vec(-1.0, 1.0).filter(lambda u: np.linalg.norm(u) > 0.1).map(lambda u: u / np.linalg.norm(u))
restitution = st.floats(min_value=0.0, max_value=1.0, exclude_min=True)
velocities = _vec(-10.0, 10.0)
#: Lees-Edwards velocity shift ``k2 gamma L`` of an image pair: none, or a box's worth. [a/time]
shifts = st.one_of(st.just(0.0), _float(-60.0, 60.0))


@PROPS
@given(k=unit_vectors, vA=velocities, vB=velocities, shift=shifts, e=restitution)
def test_collision_conserves_momentum_and_loses_one_minus_e_squared_over_four_gk_squared(k, vA, vB, shift, e):
    # the partner is B's image, moving with vB + shift e1; g includes the shift
    e1 = np.array([1.0, 0.0, 0.0])
    g = vA - vB - shift * e1
    gk_ref = float(g @ k)
    a, b = vA.copy(), vB.copy()
    gk, loss = collide(a, b, k, g, e)
    assert gk == gk_ref or math.isclose(gk, gk_ref, rel_tol=1e-14, abs_tol=1e-14)
    scale = 1.0 + np.abs(vA).sum() + np.abs(vB).sum() + abs(shift)
    np.testing.assert_allclose(a + b, vA + vB, rtol=0, atol=1e-13 * scale)
    if gk_ref >= 0.0:
        return  # receding: covered below
    img0, img1 = vB + shift * e1, b + shift * e1
    ke0 = 0.5 * (vA @ vA + img0 @ img0)
    ke1 = 0.5 * (a @ a + img1 @ img1)
    expected = 0.25 * (1.0 - e * e) * gk_ref * gk_ref
    assert abs((ke0 - ke1) - expected) <= 1e-12 * scale * scale
    assert abs(loss - expected) <= 1e-12 * (1.0 + expected)
    assert loss >= 0.0


@PROPS
@given(k=unit_vectors, vA=velocities, vB=velocities, shift=shifts, e=restitution)
def test_collision_reverses_normal_relative_velocity_times_e_and_keeps_tangential(k, vA, vB, shift, e):
    e1 = np.array([1.0, 0.0, 0.0])
    g = vA - vB - shift * e1
    gk = float(g @ k)
    a, b = vA.copy(), vB.copy()
    collide(a, b, k, g, e)
    g_after = a - b - shift * e1
    scale = 1.0 + np.abs(g).sum()
    if gk < 0.0:
        assert abs(g_after @ k - (-e * gk)) <= 1e-12 * scale
        np.testing.assert_allclose(g_after - (g_after @ k) * k, g - gk * k, rtol=0, atol=1e-12 * scale)
    else:  # a receding (or grazing) pair is left exactly as it was
        np.testing.assert_array_equal(a, vA)
        np.testing.assert_array_equal(b, vB)


@PROPS
@given(k=unit_vectors, vA=velocities, vB=velocities, e=restitution)
def test_receding_pair_is_untouched_and_loses_nothing(k, vA, vB, e):
    g = vA - vB
    if g @ k < 0.0:
        g, vA, vB = -g, vB, vA  # swap the partners: now g.k > 0 (or 0)
    a, b = vA.copy(), vB.copy()
    gk, loss = collide(a, b, k, g, e)
    assert gk >= 0.0 and loss == 0.0
    np.testing.assert_array_equal(a, vA)
    np.testing.assert_array_equal(b, vB)


#: Separations outside contact (|r| > 2a) and relative velocities that are not tiny.
separations = _vec(-12.0, 12.0).filter(lambda r: np.linalg.norm(r) > CONTACT * (1.0 + 1e-9))
rel_velocities = _vec(-10.0, 10.0).filter(lambda g: np.linalg.norm(g) > 1e-2)


@PROPS
@given(r=separations, g=rel_velocities)
def test_contact_time_is_the_first_time_the_pair_touches(r, g):
    t = contact_time(*r, *g)
    b, gg = float(r @ g), float(g @ g)
    t_closest = max(0.0, -b / gg)  # |r + g t| is smallest here (t >= 0)
    d_closest = np.linalg.norm(r + g * t_closest)
    if math.isinf(t):
        # they never touch: even the closest approach stays outside contact
        assert t > 0 and d_closest >= CONTACT - 1e-10
        return
    assert 0.0 <= t <= t_closest * (1.0 + 1e-12) + 1e-15  # on the approaching side: the first root
    assert abs(np.linalg.norm(r + g * t) - CONTACT) <= 1e-10
    # brute force: nowhere on the straight path before t are they inside contact
    ts = np.linspace(0.0, t, 257)[:-1]
    dist = np.linalg.norm(r[None, :] + g[None, :] * ts[:, None], axis=1)
    assert np.all(dist >= CONTACT - 1e-10)


@PROPS
@given(u=unit_vectors, depth=_float(1e-9, 0.5), g=rel_velocities)
def test_contact_time_of_a_pair_inside_contact_is_zero_when_approaching(u, depth, g):
    r = u * (CONTACT - depth)
    t = contact_time(*r, *g)
    if r @ g < 0.0:
        assert t == 0.0
    else:
        assert math.isinf(t)
