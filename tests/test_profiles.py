"""Profiles across x2: in a homogeneous sheared state u1(x2) = gamma x2 and n(x2) = N/L^3 within
their errors; the errors are the statistical scatter (checked on independent samples against the
binomial law); a density layer and a shear band are flagged as inhomogeneous."""
import math
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

import sheardiff
from sheardiff.params import ParameterError
from sheardiff.samplers import COORDS, Frame, Profiles, default_samplers
from sheardiff.spec import RunControl

pytestmark = pytest.mark.filterwarnings("ignore:nopython is set for njit:RuntimeWarning")

L, N = 12.0, 600


@pytest.fixture(scope="module")
def sheared():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return sheardiff.simulate(St=3.5, phi=0.2, L=12, collisions_per_particle=50, seed=0, dt_rule="paper")


def _ctx(gamma=1.0):
    return SimpleNamespace(params=SimpleNamespace(L=L, shear_rate=gamma, N=N))


def _feed(sampler, frames, gamma=1.0):
    ctx = _ctx(gamma)
    sampler.start(frames[0], ctx)
    for fr in frames[1:]:
        sampler.sample(fr)
    return sampler.finish(frames[-1], ctx, {})


def _frames(n, rng, x2=None, C1=None):
    """Independent samples of N particles: uniform positions, Maxwellian C (T = 1)."""
    out = []
    for _ in range(n):
        x = rng.uniform(0.0, L, (N, 3))
        if x2 is not None:
            x[:, 1] = x2(rng)
        C = rng.normal(0.0, 1.0, (N, 3))
        if C1 is not None:
            C[:, 0] += C1(x[:, 1])
        out.append(Frame(time=0.0, C=C, disp=np.zeros((N, 3)), n_collisions=0, virial=np.zeros((3, 3)),
                         energy_loss=0.0, x=x))
    return out


def test_profiles_are_a_default_sampler_with_a_declared_x2_coordinate():
    assert any(isinstance(s, Profiles) for s in default_samplers(RunControl()))
    assert "x2_bin" in COORDS and COORDS["x2_bin"].units == "a"
    for o in Profiles.outputs:
        assert o.units and o.long_name
        assert all(d in COORDS for d in o.dims)


def test_mean_velocity_is_the_imposed_shear_in_a_homogeneous_run(sheared):
    u1, err, x2c = sheared.u1_profile, sheared.u1_profile_err, sheared.x2_bin
    assert len(x2c) == 12 and np.allclose(np.diff(x2c), 1.0)
    assert np.all(np.isfinite(err)) and np.all(err > 0)
    # u1 = gamma x2 (gamma = 1) within ~4 errors in every slab, and the fitted slope is gamma
    assert np.all(np.abs(u1 - x2c) < 4.5 * err + 0.05)
    slope = np.polyfit(x2c, u1, 1, w=1 / err)[0]
    assert slope == pytest.approx(1.0, abs=0.05)
    assert np.all(np.abs(sheared.slip_profile) < 4.5 * sheared.slip_profile_err)


def test_density_is_uniform_and_sums_to_N_in_a_homogeneous_run(sheared):
    n = sheared.density_profile
    n_mean = sheared["N"] / 12.0**3
    assert n.mean() == pytest.approx(n_mean, rel=1e-12)  # every particle is in one slab
    assert np.all(np.abs(n - n_mean) < 4.5 * sheared.density_profile_err)
    assert sheared["homogeneous"] == 1.0 and sheared["homogeneity_z"] <= 4.0


def test_slab_kinetic_stress_averages_to_the_box_kinetic_stress(sheared):
    T_prof = sheared.T_ij_profile
    n = sheared.density_profile
    T_box = np.asarray(sheared["T_ij"])
    weighted = (T_prof * n[:, None, None]).sum(axis=0) / n.sum()
    assert np.allclose(weighted, T_box, rtol=1e-6, atol=1e-9)
    assert np.all(np.isfinite(sheared.T_ij_profile_err))


def test_profile_errors_are_the_binomial_scatter_of_independent_samples():
    rng = np.random.default_rng(1)
    res = _feed(Profiles(n_bins=12), _frames(1024, rng))
    p, volume = 1 / 12, L**3 / 12
    expected = math.sqrt(N * p * (1 - p)) / volume / math.sqrt(1024)
    assert np.median(res["density_profile_err"]) == pytest.approx(expected, rel=0.25)
    # <C1> of a slab: std 1/sqrt(N p) per sample
    assert np.median(res["slip_profile_err"]) == pytest.approx(1 / math.sqrt(N * p * 1024), rel=0.25)
    assert res["homogeneous"] == 1.0


def test_a_density_layer_is_flagged_inhomogeneous():
    rng = np.random.default_rng(2)
    layer = lambda r: np.where(r.uniform(size=N) < 0.7, r.uniform(0, L / 2, N), r.uniform(L / 2, L, N))  # noqa: E731
    res = _feed(Profiles(), _frames(256, rng, x2=layer))
    assert res["homogeneous"] == 0.0 and res["homogeneity_z"] > 4


def test_a_shear_band_is_flagged_inhomogeneous():
    rng = np.random.default_rng(3)
    band = lambda x2: 0.3 * np.sign(x2 - L / 2)  # noqa: E731 - u1 - gamma x2 jumps across the mid-plane
    res = _feed(Profiles(), _frames(256, rng, C1=band))
    assert res["homogeneous"] == 0.0
    assert np.allclose(res["u1_profile"] - (np.arange(12) + 0.5), 0.3 * np.sign(np.arange(12) - 5.5), atol=0.15)


def test_a_short_window_has_no_errors_and_no_verdict():
    res = _feed(Profiles(), _frames(5, np.random.default_rng(4)))
    assert np.all(np.isnan(res["density_profile_err"])) and math.isnan(res["homogeneous"])


@pytest.mark.parametrize("kw, name", [({"n_bins": 1}, "n_bins"), ({"n_batches": 7}, "n_batches"),
                                      ({"z_max": 0}, "z_max")])
def test_bad_profile_settings_name_the_parameter(kw, name):
    with pytest.raises(ParameterError, match=name):
        Profiles(**kw)
