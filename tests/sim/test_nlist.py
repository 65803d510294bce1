"""Per-particle neighbour lists in the frozen shear frame: criterion, shell times, relisting,
capacity overflow, and the criterion checked by brute force over sheared runs."""
import hashlib
import math

import numpy as np
import pytest

from sheardiff.params import SimParams
from sheardiff.sim import engine, nlist
from sheardiff.sim.box import min_image_array
from sheardiff.sim.cells import sigma_min, swept_dist2
from sheardiff.sim.seed import random_sequential_addition


def _swept2(r, s_lo, s_hi):
    """Least ``|S(s) r|^2`` over ``s`` in ``[s_lo, s_hi]`` for rows ``r`` (numpy, vertex form)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = np.clip(np.where(r[:, 1] != 0.0, -r[:, 0] / r[:, 1], s_lo), s_lo, s_hi)
    return (r[:, 0] + s * r[:, 1]) ** 2 + r[:, 1] ** 2 + r[:, 2] ** 2


def _brute_rows(yhat, delta_b, L, reach, s_lo=0.0, s_hi=0.0):
    """Neighbour sets of every particle in the frozen frame (O(N^2) numpy): the ``j`` whose
    separation comes within ``reach`` under the shear at some strain of ``[s_lo, s_hi]`` (a window
    per particle when ``s_lo`` is an array: the row of ``i`` is then decided at ``s_lo[i]``)."""
    N = len(yhat)
    rows = []
    for i in range(N):
        r, _ = min_image_array(yhat[i] - yhat, delta_b, L)
        d2 = _swept2(r, float(np.broadcast_to(s_lo, (N,))[i]), s_hi)
        d2[i] = np.inf
        rows.append(set(np.nonzero(d2 < reach * reach)[0].tolist()))
    return rows


def _window_end(geom):
    """End of the criterion's strain window for a list of the fixed horizon (gamma = 1)."""
    return nlist.list_strain_of(geom.s_max, 1.0)


def _rows(nl):
    return [set(nl.nbr[i, : nl.nn[i]].tolist()) for i in range(len(nl.nn))]


@pytest.mark.parametrize("seed", range(4))
def test_shell_criterion_never_misses_a_contact(seed):
    """Pairs farther apart than R in the frozen frame, moved by the affine shear over s <= s_max
    plus adversarial excursions |e_i| = delta_shell along their sheared separation, never touch."""
    rng = np.random.default_rng(seed)
    L = 12.0
    geom = nlist.shell_geometry(L, 0.2, 1.0)
    y = rng.random((300, 3)) * L
    delta_b = rng.random() * L
    iu, ju = np.triu_indices(len(y), 1)
    rho, _ = min_image_array(y[iu] - y[ju], delta_b, L)
    far = np.sqrt((rho**2).sum(1)) >= geom.radius
    for s in (0.0, 0.5 * geom.s_max, geom.s_max):
        Sr = rho[far].copy()
        Sr[:, 0] += s * rho[far, 1]
        u = Sr / np.linalg.norm(Sr, axis=1)[:, None]
        r = Sr - 2.0 * geom.delta_shell * u  # e_i - e_j = -2 delta u: straight towards each other
        assert np.linalg.norm(r, axis=1).min() > 2.0
    assert geom.radius >= (2.0 + 2.0 * geom.delta_shell) / sigma_min(geom.s_max)


@pytest.mark.parametrize("phi", [0.1, 0.3])
def test_swept_criterion_never_misses_a_contact_and_lists_fewer_pairs(phi):
    """Pairs not listed by the swept criterion (separation never within 2a + 2 delta under the
    shear at strains 0 .. s_max), moved by the shear over a dense grid of strains in that window
    with adversarial excursions, never touch; the swept list is inside the sphere ``|d| < R`` and
    smaller than it by the volume ratio ``(pi + s_max) sigma_min^3 / pi``."""
    rng = np.random.default_rng(int(10 * phi))
    L = 14.0
    geom = nlist.shell_geometry(L, phi, 1.0, step_strain=0.125)
    y = rng.random((900, 3)) * L
    delta_b = rng.random() * L
    iu, ju = np.triu_indices(len(y), 1)
    rho, _ = min_image_array(y[iu] - y[ju], delta_b, L)
    listed = np.array([swept_dist2(*r, 0.0, _window_end(geom)) for r in rho]) < geom.reach**2
    in_sphere = np.sqrt((rho**2).sum(1)) < geom.radius
    assert np.all(in_sphere[listed])
    far = ~listed & in_sphere
    for s in np.linspace(0.0, geom.s_max, 257):
        Sr = rho[far].copy()
        Sr[:, 0] += s * rho[far, 1]
        assert np.linalg.norm(Sr, axis=1).min() - 2.0 * geom.delta_shell > 2.0
    ratio = (math.pi + _window_end(geom)) * sigma_min(_window_end(geom)) ** 3 / math.pi
    assert listed.sum() / in_sphere.sum() == pytest.approx(ratio, rel=0.08)


def test_shell_time_is_the_first_crossing_of_the_shell():
    rng = np.random.default_rng(3)
    gamma, delta = 1.0, 0.4
    for _ in range(200):
        x = rng.normal(size=(1, 3))
        v = rng.normal(size=(1, 3))
        disp = rng.normal(size=(1, 3)) * 0.1
        pref = np.zeros((1, 3))
        q = rng.normal(size=1) * 0.05
        e1, e2, e3, w1, w2, w3 = nlist.excursion(x, v, disp, pref, q, 0, gamma)
        e, w = np.array([e1, e2, e3]), np.array([w1, w2, w3])
        tau = nlist.shell_time(x, v, disp, pref, q, 0, gamma, delta)
        if np.linalg.norm(e) >= delta:
            assert tau == 0.0
            continue
        np.testing.assert_allclose(np.linalg.norm(e + w * tau), delta, rtol=1e-12)
        ts = np.linspace(0.0, tau, 64)[:-1]
        assert np.all(np.linalg.norm(e[None] + w[None] * ts[:, None], axis=1) < delta)


def _fresh_list(seed, L=14.0, N=200, capacity=None):
    rng = np.random.default_rng(seed)
    geom = nlist.shell_geometry(L, 0.3, 1.0)
    x = random_sequential_addition(N, L, rng)
    nl = nlist.empty_list(N, geom.n_cells, capacity)
    delta_b = rng.random() * L
    nl, n_over = nlist.rebuild(nl, x, np.zeros((N, 3)), 0.0, delta_b, L, geom.radius, geom.n_cells, geom.reach,
                               _window_end(geom))
    return rng, geom, x, nl, delta_b, n_over


@pytest.mark.parametrize("seed", range(3))
def test_global_rebuild_lists_the_brute_force_neighbours(seed):
    rng, geom, x, nl, delta_b, n_over = _fresh_list(seed, capacity=2)
    assert n_over == 1  # capacity 2 cannot hold the rows: detected and grown
    assert _rows(nl) == _brute_rows(nl.yhat, delta_b, 14.0, geom.reach, 0.0, _window_end(geom))
    np.testing.assert_allclose(nl.yhat, x)  # strain 0: the reference points are the positions


@pytest.mark.parametrize("seed", range(3))
def test_global_rebuild_of_particles_in_cell_order_lists_the_brute_force_neighbours(seed):
    """Particles already in cell order (as after the engine's spatial sort) are scanned in place."""
    L = 14.0
    rng = np.random.default_rng(seed)
    geom = nlist.shell_geometry(L, 0.3, 1.0)
    x = random_sequential_addition(200, L, rng)
    x = np.ascontiguousarray(x[nlist.sort_order(x, L, geom.n_cells)])
    for delta_b in (0.0, rng.random() * L, L - 1e-13):
        nl = nlist.empty_list(len(x), geom.n_cells, 2)
        nl, n_over = nlist.rebuild(nl, x, np.zeros_like(x), 0.0, delta_b, L, geom.radius, geom.n_cells,
                                   geom.reach, _window_end(geom))
        assert n_over == 1
        assert _rows(nl) == _brute_rows(nl.yhat, delta_b, L, geom.reach, 0.0, _window_end(geom))


#: Regression pins (labelled as such): the first 16 hex digits of the SHA-256 of the rows
#: ``nbr[i, :nn[i]]`` (in order) of :func:`nlist.rebuild` as version 0.4.0 filled them (pair list
#: in scan order, then the rows), for uniform random points (seeded) in boxes ``(L, R)`` of 3 or 4
#: cells per side, in their own order and in cell order (``True``), at the Lees-Edwards offsets
#: ``0, 0.37 L, 0.5 L + 0.2``, with the sphere criterion (``reach = R``, no strain window). The order of a row is the order in which the drift meets the
#: candidate pairs: the same rows keep the engine's trajectories equal to the bit.
_ROW_PINS = {
    (7.8, 2.6, False): ('b29e1f82ef55a487', '9fac0ac314823803', '49ca58ab38a9ddb9'),
    (7.8, 2.6, True): ('6824f4a183b0270e', '74520bfca31f20df', 'ae48a93039956d09'),
    (12.0, 2.6, False): ('c7138319ffb487cf', '23fe7efbe3691d31', 'e169cf0a19d34c57'),
    (12.0, 2.6, True): ('404484f26ececbf1', '9f1ab9fceacd5a87', 'c09a2cf7d74e7708'),
    (12.0, 3.9, False): ('2b1ad93a1b151f25', '717576ef0bb43ecc', '8171422fa823c47d'),
    (12.0, 3.9, True): ('0a877a3371da48fe', '2f2c912f1b2bd994', '2e04fc8af6a10180'),
    (15.3, 5.0, False): ('c27763f54adf3771', 'aaa74aa4f0ea5af0', '8fe7785b36cef206'),
    (15.3, 5.0, True): ('7766a4339ec94879', 'd8a4875da8f5831b', 'a998e75fab1c488c'),
}


def _row_digest(nl):
    h = hashlib.sha256()
    for i in range(len(nl.nn)):
        h.update(np.asarray(nl.nbr[i, : nl.nn[i]], dtype="<i8").tobytes() + b"|")
    return h.hexdigest()[:16]


@pytest.mark.parametrize("key", list(_ROW_PINS))
def test_global_rebuild_rows_keep_their_content_and_order(key):
    L, R, in_cell_order = key
    rng = np.random.default_rng(int(10 * L))
    N = int(0.3 * L**3 / 4.18879)
    nc = int(L // R)
    x = rng.random((N, 3)) * L
    if in_cell_order:
        x = x[nlist.sort_order(x, L, nc)]
    got = []
    for delta_b in (0.0, 0.37 * L, 0.5 * L + 0.2):
        nl = nlist.empty_list(N, nc)
        nl, _ = nlist.rebuild(nl, x, np.zeros((N, 3)), 0.0, delta_b, L, R, nc, R, 0.0)
        got.append(_row_digest(nl))
    assert tuple(got) == _ROW_PINS[key]


@pytest.mark.parametrize("seed", range(3))
def test_relisting_keeps_every_row_equal_to_brute_force_and_grows_on_overflow(seed):
    """Shell events at increasing strains (particles moved anywhere, images included): the rows
    stay symmetric and equal to the brute-force neighbours of the reference points (each pair
    decided at the strain of the later listing of its two particles, the window from there to the
    horizon); a row that would overflow its capacity is detected and the list enlarged, never
    truncated."""
    L = 14.0
    rng, geom, x, nl, delta_b, _ = _fresh_list(seed, L=L)
    full = int(nl.nn.max())
    nl = nlist.NeighbourList(*(a for a in nl[:3]), nl.nbr[:, :full].copy(), *(a for a in nl[4:]))
    N = len(x)
    disp = rng.normal(size=(N, 3))
    cand = np.empty(N, dtype=np.int64)
    n_over_total = 0
    listed_at = np.zeros(N)  # strain of each particle's latest listing (the rebuild: 0)
    for k, s in enumerate(np.sort(rng.random(300)) * geom.s_max):
        i = int(rng.integers(N))
        listed_at[i] = s
        if k % 3 == 0:  # onto another particle's reference point: a crowded row
            j = int(rng.integers(N))
            x[i] = nl.yhat[j] + rng.normal(size=3) * 0.3
            x[i, 0] += s * x[i, 1]
        else:
            x[i] = rng.random(3) * 3 * L - L  # any image
        nl, n_over = nlist.relist(nl, x, disp, i, s, L, geom.radius, geom.n_cells, cand, geom.reach,
                                  _window_end(geom))
        n_over_total += n_over
        np.testing.assert_array_equal(nl.pref[i], disp[i])
        y = x[i].copy()
        y[0] -= s * y[1]
        r, _ = min_image_array((y - nl.yhat[i])[None], delta_b, L)
        assert np.abs(r).max() < 1e-12  # Yhat_i is an image of S(s)^-1 x_i
    assert n_over_total > 0 and nl.nbr.shape[1] > full
    rows = _rows(nl)
    # pair (i, j) was decided when the later-listed of the two was listed
    decided = [{j for j in row if listed_at[j] <= listed_at[i]}
               for i, row in enumerate(_brute_rows(nl.yhat, delta_b, L, geom.reach, listed_at, _window_end(geom)))]
    brute = [decided[i] | {j for j in range(N) if i in decided[j]} for i in range(N)]
    assert rows == brute
    assert all(i in rows[j] for i in range(N) for j in rows[i])
    # the cell lists still hold every particle once, in its cell
    seen = []
    for c in range(geom.n_cells**3):
        j = nl.head[c]
        while j >= 0:
            assert nl.cell_of[j] == c
            seen.append(j)
            j = nl.nxt[j]
    assert sorted(seen) == list(range(N))


@pytest.mark.parametrize("dt,St,phi,shell,T0", [(0.01, 2.0, 0.3, 0.3, 4.0), (0.3, 10.0, 0.2, 0.3, 4.0),
                                                (0.7, 5.0, 0.35, 0.2, 4.0), (0.3, 5.0, 0.3, None, 4.0),
                                                (0.125, 10.0, 0.3, None, 70.0)])
def test_list_criterion_holds_over_sheared_runs_checked_by_brute_force(dt, St, phi, shell, T0, monkeypatch):
    """After every step of sheared runs (short and long steps, thin shells for many shell events
    and the default geometry): every excursion inside its shell, the identity
    r_ij = S(s)(Yhat_i - Yhat_j) + e_i - e_j for all listed-radius pairs, and every pair that is
    not listed apart (no unlisted pair at contact). With the default geometry the horizon is the
    adaptive one (at St 10, phi 0.30 a fraction of a step, several lists per step)."""
    if shell is not None:  # a fixed long horizon: many shell events
        monkeypatch.setattr(nlist, "S_MAX", 0.4)
        monkeypatch.setattr(nlist, "HORIZON_EXCURSION", 0.0)
    p = SimParams(phi=phi, St=St, L=9.6, T0=T0, seed=2, shell_width=shell)
    s = engine.init(p)
    s.dt = dt
    worst_e, worst_margin, worst_err = 0.0, math.inf, 0.0
    for _ in range(25):
        s = engine.advance(s, p, 1)
        x, disp = s.x[s.perm], s.disp[s.perm]
        e_max, margin, err = nlist.unlisted_contact_margin(x, disp, s.nlist, s.time, p.shear_rate, p.L,
                                                           s.list_geometry)
        worst_e, worst_margin, worst_err = max(worst_e, e_max), min(worst_margin, margin), max(worst_err, err)
    assert worst_e <= 1.0 + 1e-9
    assert worst_err < 1e-9
    assert worst_margin > 0.0
    assert s.n_shell > (p.N if shell is not None else 0) and s.n_collisions > p.N and s.max_overlap < 1e-9
    if T0 > 10.0:  # hot: the adaptive horizon is a fraction of a step
        assert s.n_subdrifts >= 25 and s.nlist.horizon[0] < 0.5 * p.shear_rate * dt


def test_spatial_sorting_keeps_the_public_particle_order(monkeypatch):
    """The kernel reorders particles (perm is not the identity) but x, v, disp come back in the
    original order: the same run without sorting gives the same arrays."""
    p = SimParams(phi=0.2, St=5.0, L=12.0, T0=1.0, seed=6)
    s0 = engine.init(p)
    s0.dt = 0.05
    a = engine.advance(s0, p, 12)
    assert not np.array_equal(a.perm, np.arange(p.N))
    monkeypatch.setattr(engine, "SORT", False)
    b = engine.advance(s0, p, 12)
    np.testing.assert_array_equal(b.perm, np.arange(p.N))
    assert a.n_collisions == b.n_collisions > 0
    for name in ("x", "v", "disp"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=1e-9)


def test_collisions_do_not_depend_on_the_shell_width():
    """The shell width is a numerical choice: a thin shell (many re-listings) and a thick one
    (many neighbours) give the same collisions, pair by pair, at the same times (to roundoff;
    compared before chaos amplifies the roundoff)."""
    logs = []
    for width in (0.1, 1.5):
        p = SimParams(phi=0.3, St=3.0, L=12.0, T0=2.0, seed=4, shell_width=width)
        s = engine.init(p)
        log = {"capacity": 20000}
        s = engine.advance(s, p, 20, event_log=log)
        logs.append((log, s))
    (a, sa), (b, sb) = logs
    assert sa.n_shell > 3 * sb.n_shell and sa.list_geometry.radius < sb.list_geometry.radius
    n = min(len(a["t"]), len(b["t"]))
    assert n > 300
    k = n // 2  # the first half: roundoff has not grown yet
    np.testing.assert_array_equal(np.sort(a["pairs"][:k], axis=1), np.sort(b["pairs"][:k], axis=1))
    np.testing.assert_allclose(a["t"][:k], b["t"][:k], rtol=0, atol=1e-9)


def _stencil_scan(nl, i, L, R, nc, reach, s_lo, s_hi):
    """The 27-cell scan without skipping cells (Python): the candidates of ``i`` in visiting order
    (swept distance below ``reach`` over the strains ``s_lo .. s_hi``)."""
    w = L / nc
    delta_b = float(nl.delta_b[0])
    y1, y2, y3 = nl.yhat[i]

    def b(v):
        return min(max(int(math.floor(v / w)), 0), nc - 1)

    out = []
    cy, cz = b(y2), b(y3)
    for dy in (-1, 0, 1):
        ry, u = cy + dy, y1
        if ry >= nc:
            ry, u = ry - nc, y1 - delta_b
        elif ry < 0:
            ry, u = ry + nc, y1 + delta_b
        u -= math.floor(u / L) * L
        cx = b(u)
        for dx in (-1, 0, 1):
            for dz in (-1, 0, 1):
                j = nl.head[(((cx + dx) % nc) * nc + ry) * nc + (cz + dz) % nc]
                while j >= 0:
                    if j != i:
                        r, _ = min_image_array((nl.yhat[i] - nl.yhat[j])[None], delta_b, L)
                        if _swept2(r, s_lo, s_hi)[0] < reach * reach:
                            out.append(int(j))
                    j = nl.nxt[j]
    return out


@pytest.mark.parametrize("swept", [False, True])
@pytest.mark.parametrize("L, phi, seed", [(12.0, 0.2, 0), (10.0, 0.3, 1), (16.0, 0.05, 2), (13.0, 0.1, 3)])
def test_neighbours_of_skips_only_empty_cells_and_keeps_the_scan_order(L, phi, seed, swept):
    """neighbours_of (which skips the stencil cells farther than R) lists the candidates of the
    full 27-cell scan, in its order, with points on and near the cell faces: within R (sphere), and
    by the swept criterion over a strain window that starts inside the horizon."""
    rng = np.random.default_rng(seed)
    geom = nlist.shell_geometry(L, phi, 1.0)
    nc, R = geom.n_cells, geom.radius
    window = (geom.reach, 0.4 * _window_end(geom), _window_end(geom)) if swept else (R, 0.0, 0.0)
    w = L / nc
    x = rng.random((400, 3)) * L
    # points on, just below and just above cell faces, and at the box faces
    x[:60] = np.round(x[:60] / w) * w
    x[60:90] = np.nextafter(np.round(x[60:90] / w) * w, -np.inf)
    x[90:120] = np.nextafter(np.round(x[90:120] / w) * w, np.inf)
    x = np.where(x >= L, np.nextafter(L, 0.0), np.maximum(x, 0.0))
    nl = nlist.empty_list(len(x), nc, 400)
    nl, _ = nlist.rebuild(nl, x, np.zeros_like(x), 0.0, rng.random() * L, L, R, nc, R, 0.0)
    cand = np.empty(len(x), dtype=np.int64)
    for i in range(len(x)):
        m = nlist.neighbours_of(nl.yhat, nl.head, nl.nxt, float(nl.delta_b[0]), i, L, R, nc, cand, *window)
        assert cand[:m].tolist() == _stencil_scan(nl, i, L, R, nc, *window)


def test_a_horizon_fitted_to_whole_steps_is_a_multiple_of_the_step_and_never_longer():
    m = 1.0 + nlist.HORIZON_MARGIN
    assert nlist.fitted_horizon(0.2, 0.125) == pytest.approx(0.125 * m, rel=1e-15)
    assert nlist.fitted_horizon(0.2, 0.0875) == pytest.approx(0.175 * m, rel=1e-15)
    assert nlist.fitted_horizon(0.2, 0.025) == pytest.approx(0.2 * m, rel=1e-12)  # eight steps exactly
    for s_max, step in ((0.08, 0.125), (0.2, None), (math.inf, 0.1), (0.2, 0.0)):  # shorter than a step, or none
        assert nlist.fitted_horizon(s_max, step) == s_max
    rng = np.random.default_rng(0)
    for s_max, step in zip(rng.uniform(0.05, 0.5, 200), rng.uniform(0.01, 0.5, 200)):
        fitted = nlist.fitted_horizon(s_max, step)
        if step <= s_max:
            k = fitted / (step * m)
            assert abs(k - round(k)) < 1e-9 and 1 <= round(k) <= s_max / step
    geom = nlist.shell_geometry(48.0, 0.15, 1.0, 0.9)
    fitted = nlist.shell_geometry(48.0, 0.15, 1.0, 0.9, step_strain=0.125)
    assert fitted.s_max < geom.s_max and fitted.radius < geom.radius and fitted.delta_shell == geom.delta_shell
    # the adaptive horizon's cap: S_MAX_ADAPTIVE in whole steps where its cells fit, shortened in small boxes
    assert fitted.s_cap == pytest.approx(4 * 0.125 * m, rel=1e-12)
    caps = []
    for L, phi, width in ((9.6, 0.3, None), (9.0, 0.25, 0.05), (12.0, 0.05, 1.5), (48.0, 0.05, 1.5)):
        g = nlist.shell_geometry(L, phi, 1.0, width, step_strain=0.125)
        assert g.s_max <= g.s_cap <= nlist.S_MAX_ADAPTIVE * m
        assert math.floor(L / nlist.horizon_radius(g.reach, g.s_cap, 1.0)) >= 3
        assert g.radius == nlist.horizon_radius(g.reach, g.s_max, 1.0)
        caps.append(g.s_cap)
    assert min(caps) < nlist.S_MAX_ADAPTIVE and max(caps) == pytest.approx(nlist.S_MAX_ADAPTIVE * m)


@pytest.mark.parametrize("integrator,St,phi,steps,steps_per_rebuild",
                         [("split", 5.0, 0.15, 40, 1), ("split", 3.5, 0.1, 40, 2), ("exact", 1.0, 0.1, 40, 2),
                          ("split", 1.0, 0.1, 80, 8)])
def test_a_horizon_fitted_to_whole_steps_rebuilds_every_k_steps_and_leaves_the_split_trajectory(
        integrator, St, phi, steps, steps_per_rebuild, monkeypatch):
    """The engine rebuilds every k steps (strain steps 0.125, 0.0875, 0.1, 0.025 against a horizon
    of 0.2: k = 1, 2, 2, 8) and never cuts a drift. Where the horizon is not a whole number of
    steps, the split engine's trajectory is the same to the bit as with the unfitted horizon (its
    larger radius only adds pairs that cannot touch). Where it is exactly k steps, the unfitted
    horizon was cut by a roundoff after k - 1 steps now and then (exact flights: 23 rebuilds in 40
    steps instead of 20; split at St 1: 11 in 80 instead of 10), so those trajectories differ.
    (The fixed horizon; the adaptive one is fitted by nlist.choose_horizon.)"""
    monkeypatch.setattr(nlist, "HORIZON_EXCURSION", 0.0)
    p = SimParams(St=St, phi=phi, L=16.0, seed=3, integrator=integrator, T0=1.0)
    s = engine.advance(engine.init(p), p, steps)
    assert s.n_rebuilds == steps // steps_per_rebuild and s.n_subdrifts == 0 and s.n_collisions > 0.4 * p.N
    monkeypatch.setattr(nlist, "fitted_horizon", lambda s_max, step_strain: s_max)
    u = engine.advance(engine.init(p), p, steps)
    if steps_per_rebuild * p.dt < 0.2 * (1 - 1e-9):  # the fitted horizon is shorter: same bits
        assert u.list_geometry.radius > s.list_geometry.radius
        assert u.n_rebuilds == s.n_rebuilds and u.n_collisions == s.n_collisions
        for name in ("x", "v", "disp"):
            np.testing.assert_array_equal(getattr(u, name), getattr(s, name))
    else:  # a horizon of exactly k steps (the same radius, to the margin)
        assert u.n_rebuilds > s.n_rebuilds


@pytest.mark.parametrize("St, phi, T0, steps", [(5.0, 0.15, 8.0, 60), (10.0, 0.3, 70.0, 12)])
def test_the_swept_list_gives_the_same_collisions_to_the_bit_as_a_larger_list(St, phi, T0, steps, monkeypatch):
    """Both lists are complete, so a sheared run with the swept criterion and the same run with a
    larger reach (the sphere bound R of the fixed horizon swept by the shear: a superset, with
    every pair of the old sphere list) meet the same collisions at the same times and end in the
    same state, to the bit; the swept rows are shorter."""
    p = SimParams(phi=phi, St=St, L=14.0, T0=T0, seed=3)
    s0 = engine.init(p)
    runs = {}
    swept_config = engine.kernel_config
    for name in ("swept", "sphere"):
        if name == "sphere":
            monkeypatch.setattr(engine, "kernel_config",
                                lambda st, pr: swept_config(st, pr)._replace(reach=swept_config(st, pr).radius))
        log = {"capacity": 200_000}
        runs[name] = (engine.advance(s0, p, steps, event_log=log), log)
    (a, la), (b, lb) = runs["swept"], runs["sphere"]
    assert a.n_collisions == b.n_collisions > 5 * p.N and a.n_shell == b.n_shell > 0
    np.testing.assert_array_equal(la["t"], lb["t"])
    np.testing.assert_array_equal(np.sort(la["pairs"], axis=1), np.sort(lb["pairs"], axis=1))
    for name in ("x", "v", "disp"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.nlist.nn.mean() < 0.95 * b.nlist.nn.mean()


def _horizon_reference(u, gamma, dt, delta, excursion, s_cap):
    """choose_horizon written out (Python): nearest whole steps or whole fraction of a step."""
    s = excursion * delta * gamma / u
    ss = gamma * dt
    s = round(s / ss) * ss if s >= ss else ss / round(ss / s)
    return min(s * (1.0 + nlist.HORIZON_MARGIN), s_cap)


def test_the_adaptive_horizon_is_the_rms_speed_rule_fitted_to_whole_steps_or_fractions():
    """choose_horizon from the rms peculiar speed of the state (v - gamma x2 e1): the time in which
    it crosses HORIZON_EXCURSION shell widths, as k steps or 1/k step, capped; the fixed horizon
    for excursion 0. Without shear the refresh time: that time itself in whole steps (at least one),
    never (inf) at rest or for excursion 0."""
    rng = np.random.default_rng(4)
    gamma, dt, delta, c, s_cap = 1.0, 0.125, 0.5, 0.65, 0.5
    for u in (0.05, 0.3, 1.0, 2.5, 2.7, 3.0, 7.0, 14.5, 40.0):
        x = rng.random((500, 3)) * 10.0
        C = rng.normal(size=(500, 3))
        C *= u / np.sqrt((C**2).sum(1).mean())  # rms |C| = u exactly
        v = C.copy()
        v[:, 0] += gamma * x[:, 1]
        got = nlist.choose_horizon(x, v, gamma, dt, delta, c, 0.08, s_cap)
        assert got == pytest.approx(_horizon_reference(u, gamma, dt, delta, c, s_cap), rel=1e-12)
        k = got / (1 + nlist.HORIZON_MARGIN) / (gamma * dt)
        assert got == s_cap or abs(k - round(k)) < 1e-9 or abs(1 / k - round(1 / k)) < 1e-9
    assert nlist.choose_horizon(x, v, gamma, dt, delta, 0.0, 0.08, s_cap) == 0.08
    for u in (0.05, 0.3, 1.0, 3.0, 40.0):  # no shear: v = C
        C = rng.normal(size=(500, 3))
        C *= u / np.sqrt((C**2).sum(1).mean())
        k = max(1, round(c * delta / (u * dt)))
        assert nlist.choose_horizon(x, C, 0.0, dt, delta, c, 0.08, s_cap) == pytest.approx(
            k * dt * (1 + nlist.HORIZON_MARGIN), rel=1e-12)
        assert nlist.list_lifetime(nlist.choose_horizon(x, C, 0.0, dt, delta, c, 0.08, s_cap), 0.0) > k * dt
    assert nlist.choose_horizon(x, C, 0.0, dt, delta, 0.0, 0.08, s_cap) == np.inf
    assert nlist.choose_horizon(x, 0.0 * C, 0.0, dt, delta, c, 0.08, s_cap) == np.inf
    assert nlist.choose_horizon(x, 1e-12 * C, 0.0, dt, delta, c, 0.08, s_cap) == np.inf  # nearly at rest
    assert nlist.choose_horizon(x, np.zeros_like(v) + gamma * x[:, 1:2] * [1, 0, 0], gamma, dt, delta, c, 0.08,
                                s_cap) == s_cap  # at rest in the shear flow: the cap


def test_the_adaptive_horizon_changes_no_collision_and_rebuilds_k_times_a_step_when_hot(monkeypatch):
    """A hot dense run (rms speed ~14: lists of a fraction of a step) with the adaptive horizon
    and with the fixed one meets the same collisions at the same times (to roundoff, before chaos
    amplifies it); the adaptive one rebuilds several times per step and re-lists fewer particles;
    its trajectory does not depend on how the steps are split into calls."""
    p = SimParams(phi=0.3, St=10.0, L=12.0, T0=70.0, seed=4)
    s0 = engine.init(p)
    runs = []
    adaptive = nlist.HORIZON_EXCURSION
    for c in (adaptive, 0.0):
        monkeypatch.setattr(nlist, "HORIZON_EXCURSION", c)
        log = {"capacity": 200_000}
        runs.append((engine.advance(s0, p, 16, event_log=log), log))
    (a, la), (b, lb) = runs
    assert a.n_rebuilds >= 3 * 16 and b.n_rebuilds <= 2 * 16 and a.n_shell < 0.5 * b.n_shell
    n = min(len(la["t"]), len(lb["t"]))
    assert n > 5 * p.N
    k = n // 5  # (dense and hot: the roundoff grows to 1e-9 within a third of the run)
    np.testing.assert_array_equal(np.sort(la["pairs"][:k], axis=1), np.sort(lb["pairs"][:k], axis=1))
    np.testing.assert_allclose(la["t"][:k], lb["t"][:k], rtol=0, atol=1e-9)
    monkeypatch.setattr(nlist, "HORIZON_EXCURSION", adaptive)
    one = engine.advance(s0, p, 16)
    split = s0
    for m in (3, 1, 5, 7):
        split = engine.advance(split, p, m)
    for name in ("x", "v", "disp", "virial"):
        np.testing.assert_array_equal(getattr(split, name), getattr(one, name))
    assert split.n_rebuilds == one.n_rebuilds == a.n_rebuilds


def test_without_kicks_or_shear_merged_steps_and_refreshed_lists_meet_the_same_collisions(monkeypatch):
    """Equilibrium (no drag, no shear): the steps up to each list refresh are one drift, and the
    lists are refreshed after the excursion rule's time. The collisions are those of one drift per
    step (calls of one step each) and of lists never refreshed (excursion 0), at the same times to
    roundoff; the refreshes replace most shell events; the call ends at its last step."""
    p = SimParams(phi=0.3, L=16.0, shear_rate=0.0, tau_p=np.inf, T0=1.0, seed=3)
    s0 = engine.init(p)
    n_steps = 60
    log = {"capacity": 200_000}
    merged = engine.advance(s0, p, n_steps, event_log=log)
    t, pairs = [log["t"]], [log["pairs"]]
    s = s0
    for _ in range(n_steps):  # one drift per step
        one = {"capacity": 200_000}
        s = engine.advance(s, p, 1, event_log=one)
        t.append(one["t"])
        pairs.append(one["pairs"])
    monkeypatch.setattr(nlist, "HORIZON_EXCURSION", 0.0)
    never = {"capacity": 200_000}
    kept = engine.advance(s0, p, n_steps, event_log=never)
    runs = [(log["t"], log["pairs"]), (np.concatenate(t[1:]), np.concatenate(pairs[1:])), (never["t"], never["pairs"])]
    n = min(len(r[0]) for r in runs)
    assert n > 5 * p.N
    k = n // 4  # (dense: the roundoff of the predictions grows chaotically)
    for tt, pp in runs[1:]:
        np.testing.assert_array_equal(np.sort(pp[:k], axis=1), np.sort(runs[0][1][:k], axis=1))
        np.testing.assert_allclose(tt[:k], runs[0][0][:k], rtol=0, atol=1e-9)
    life = nlist.list_lifetime(float(merged.nlist.horizon[0]), 0.0)
    assert p.dt < life < 8 * p.dt  # a few steps at phi 0.3, T 1
    assert merged.n_rebuilds >= n_steps * p.dt / life - 1 and kept.n_rebuilds <= 2
    assert merged.n_shell < 0.3 * kept.n_shell
    assert merged.time == pytest.approx(s.time) == pytest.approx(n_steps * p.dt)
