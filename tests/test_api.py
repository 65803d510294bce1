"""sheardiff.simulate: the run loop, the summary contract, netCDF round trip, end-to-end physics."""
import json
import math
import warnings

import numpy as np
import pytest
import xarray as xr

import sheardiff
from sheardiff.params import ParameterError
from sheardiff.result import SUMMARY_KEYS, Result, from_json
from sheardiff.theory import g0

pytestmark = pytest.mark.filterwarnings("ignore:nopython is set for njit:RuntimeWarning")

CONTRACT_KEYS = ["inputs", "N", "phi", "dt", "steps", "time", "T", "T_ij", "T_ij_err", "tau_c",
                 "collision_frequency", "n_collisions", "collisional_stress", "pressure",
                 "energy_balance_residual", "D", "D_err", "D_green_kubo", "max_overlap", "wall_time_s"]


@pytest.fixture(scope="module")
def sheared():
    """A tiny ignited sheared run (St 3.5, phi 0.2, N = 83)."""
    return sheardiff.simulate(St=3.5, phi=0.2, L=12, collisions_per_particle=50, seed=0)


@pytest.fixture(scope="module")
def equilibrium():
    """Elastic hard-sphere gas: no shear, no drag (St = inf), T0 = 1, phi = 0.3 (N = 124)."""
    return sheardiff.simulate(tau_p=math.inf, shear_rate=0.0, T0=1.0, phi=0.3, L=12,
                              collisions_per_particle=100, seed=2)


def test_summary_has_exactly_the_contract_keys(sheared):
    s = sheared.summary()
    assert list(s)[: len(CONTRACT_KEYS)] == CONTRACT_KEYS == list(SUMMARY_KEYS)  # contract first, extras after
    for k in ("T_ij", "T_ij_err", "collisional_stress", "D", "D_err", "D_green_kubo"):
        assert isinstance(s[k], list) and np.asarray(s[k]).shape == (3, 3), k
    for k in ("phi", "St", "tau_p", "e", "L", "shear_rate", "T0", "seed", "collisions_per_particle",
              "dt_factor", "dt_rule", "dt", "max_time"):
        assert k in s["inputs"], k
    assert json.loads(json.dumps(s)) == s
    assert s["N"] == 83 and s["phi"] == pytest.approx(83 * 4 * math.pi / 3 / 12**3)
    assert s["T"] == pytest.approx(np.trace(s["T_ij"]) / 3)
    assert s["collision_frequency"] == pytest.approx(1 / s["tau_c"])
    # averaging lasted at least the requested collisions and the MSD turned diffusive
    assert 2 * s["n_collisions"] / s["N"] >= 50
    assert sheared.diagnostics["steady"] and sheared.diagnostics["diffusive"]
    assert s["max_overlap"] < 1e-9
    assert s["time"] == pytest.approx(s["steps"] * s["dt"])


def test_encounters_are_at_most_the_collisions_and_no_repeat_in_an_ignited_run(sheared):
    s = sheared.summary()
    assert s["tau_encounter"] >= s["tau_c"]
    assert s["collisions_per_encounter"] == pytest.approx(s["tau_encounter"] / s["tau_c"], rel=1e-12)
    assert 1.0 <= s["collisions_per_encounter"] < 1.1  # ignited: a pair rarely collides twice in a row
    assert sheared.to_xarray().attrs["tau_encounter"] == pytest.approx(s["tau_encounter"])


def test_a_run_with_exact_flights_balances_its_energy_and_is_reproducible():
    """St 3.5, phi 0.2, N = 83 with exact flights: dt = 0.125 only paces the samples; shear work =
    drag dissipation over the window (e = 1); the same seed gives the same summary."""
    kw = dict(St=3.5, phi=0.2, L=12, collisions_per_particle=50, seed=0, integrator="exact")
    a, b = sheardiff.simulate(**kw).summary(), sheardiff.simulate(**kw).summary()
    assert a["inputs"]["integrator"] == "exact" and a["dt"] == pytest.approx(0.125)
    assert a["max_overlap"] < 1e-9 and math.isfinite(a["tau_c"])
    assert abs(a["energy_balance_residual"]) < 0.08
    assert (a["T"], a["n_collisions"], a["D"]) == (b["T"], b["n_collisions"], b["D"])


def test_kinetic_stress_of_a_sheared_suspension_is_anisotropic(sheared):
    T = np.asarray(sheared["T_ij"])
    err = np.asarray(sheared["T_ij_err"])
    assert np.all(err > 0) and np.all(err < 0.2 * np.trace(T) / 3)
    assert T[0, 1] < -3 * err[0, 1]  # shear stress: C1 C2 anticorrelated
    assert T[0, 0] > T[1, 1]  # energy enters through the flow component
    assert np.asarray(sheared["collisional_stress"])[0, 1] < 0


def test_energy_balance_in_shear(sheared):
    """-gamma (n T12 + P^c_12) = 3 n T / tau_p (e = 1) over the averaging window."""
    s = sheared.summary()
    assert abs(s["energy_balance_residual"]) < 0.08
    # the reported residual is the balance of the reported stresses, recomputed here by hand
    gamma, tau_p = s["inputs"]["shear_rate"], s["inputs"]["St"] / s["inputs"]["shear_rate"]
    n = s["N"] / s["inputs"]["L"] ** 3
    T, P = np.asarray(s["T_ij"]), np.asarray(s["collisional_stress"])
    production = -gamma * (n * T[0, 1] + P[0, 1])
    drag = n * np.trace(T) / tau_p
    assert production > 0 and drag > 0
    assert s["energy_balance_residual"] == pytest.approx((production - drag) / max(production, drag), rel=1e-9)


def test_msd_and_green_kubo_agree_in_a_sheared_run(sheared):
    D = np.asarray(sheared["D"])
    err = np.hypot(np.asarray(sheared["D_err"]), sheared.diagnostics["D_green_kubo_err"])
    G = np.asarray(sheared["D_green_kubo_sym"])
    assert np.all(np.diag(D) > 0)
    assert np.all(np.abs(D - G) < 4 * err + 0.02 * np.abs(G).max())


def test_equilibrium_gas_follows_enskog_and_carnahan_starling(equilibrium):
    """Enskog collision frequency 12 phi g sqrt(T)/sqrt(pi), pressure n T (1 + 4 phi g)."""
    s = equilibrium.summary()
    n = s["N"] / 12.0**3
    phi = s["phi"]
    g = float(g0(phi, "carnahan-starling"))
    assert s["pressure"] / (n * s["T"]) == pytest.approx(1 + 4 * phi * g, rel=0.04)
    assert s["collision_frequency"] == pytest.approx(12 * phi * g * math.sqrt(s["T"] / math.pi), rel=0.04)
    # nothing produced, nothing dissipated: the fluctuation energy of every sample is the same
    trace = np.trace(equilibrium.T_ij_series, axis1=1, axis2=2)
    assert len(trace) > 10 and np.ptp(trace) < 1e-11 * trace.mean()
    assert s["inputs"]["St"] == math.inf and s["inputs"]["tau_p"] == math.inf
    # isotropic: no shear stress
    T = np.asarray(s["T_ij"])
    assert abs(T[0, 1]) < 4 * s["T_ij_err"][0][1] + 1e-3
    # self-diffusion near Enskog a sqrt(pi T) / (8 phi g) (MD rises above it at moderate phi)
    D_enskog = math.sqrt(math.pi * s["T"]) / (8 * phi * g)
    D = np.diag(np.asarray(s["D"]))
    assert np.all((0.85 * D_enskog < D) & (D < 1.5 * D_enskog))
    G = np.diag(np.asarray(s["D_green_kubo_sym"]))
    err = np.hypot(np.diag(np.asarray(s["D_err"])), np.diag(equilibrium.diagnostics["D_green_kubo_err"]))
    assert np.all(np.abs(D - G) < 4 * err)


def test_netcdf_round_trip_keeps_summary_curves_and_inf(equilibrium, sheared, tmp_path):
    for res, name in ((equilibrium, "eq.nc"), (sheared, "sh.nc")):
        ds = res.to_xarray()
        for var, dims in (("T_ij", ("time", "i", "j")), ("msd", ("lag", "i", "j")), ("vacf", ("gk_lag", "i", "j")),
                          ("velocity_pdf", ("component", "velocity_bin")), ("T_transient", ("transient_time",))):
            assert ds[var].dims == dims
        for attr in ("t_steady", "averaging_time", "summary_json", "St", "phi", "N", "T", "tau_c"):
            assert attr in ds.attrs
        path = tmp_path / name
        ds.to_netcdf(path)
        with xr.open_dataset(path) as back:
            again = Result.from_xarray(back.load())
        assert again.summary() == res.summary()
        assert np.array_equal(again.msd, res.msd) and np.array_equal(again.gk_lag, res.gk_lag)
        assert np.array_equal(again.T_ij_series, res.T_ij_series)
        assert again.diagnostics["t_steady"] == res.diagnostics["t_steady"]
        assert again.diagnostics["diffusive"] == res.diagnostics["diffusive"]
    assert Result.from_xarray(xr.open_dataset(tmp_path / "eq.nc")).inputs["St"] == math.inf
    # the pdf is normalised
    ds = equilibrium.to_xarray()
    w = float(ds.velocity_bin[1] - ds.velocity_bin[0])
    assert np.allclose(ds.velocity_pdf.sum("velocity_bin") * w, 1.0, atol=1e-6)


def test_same_seed_same_run():
    kw = dict(St=5.0, phi=0.1, L=12, collisions_per_particle=20, seed=3)
    a, b = sheardiff.simulate(**kw).summary(), sheardiff.simulate(**kw).summary()
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b


def test_max_time_caps_a_run_that_never_becomes_steady():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = sheardiff.simulate(St=math.inf, phi=0.1, L=12, collisions_per_particle=20, max_time=4.0)
    assert any("no steady state" in str(w.message) for w in caught)
    assert not r.diagnostics["steady"]
    assert r["time"] < 4.0 + 0.5
    assert r["energy_balance_residual"] == pytest.approx(1.0)  # shear heating, no sink


def test_a_gas_cooling_by_drag_freezes_and_the_run_still_ends():
    """No shear, finite tau_p: T decays as exp(-2t/tau_p), collisions stop; the balance is pure loss."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = sheardiff.simulate(tau_p=0.5, shear_rate=0.0, T0=1.0, phi=0.1, L=10, collisions_per_particle=20,
                               freeze_factor=20)
    assert any("froze" in str(w.message) for w in caught)
    assert r["T"] < 1e-20 and r["n_collisions"] == 0 and r["tau_c"] == math.inf
    assert r["energy_balance_residual"] == pytest.approx(-1.0)
    stored = r.to_xarray().attrs["summary_json"]
    assert json.loads(stored)["tau_c"] == "inf"  # strict JSON: inf written as a string
    assert from_json(stored)["tau_c"] == math.inf


@pytest.mark.parametrize("kwargs, word", [
    (dict(St=5.0, phi=0.5), "phi"), (dict(St=-1.0, phi=0.1), "St"), (dict(St=5.0), "phi"),
    (dict(St=5.0, phi=0.1, e=1.5), "e"), (dict(St=5.0, phi=0.1, L=4.0), "L"),
    (dict(St=5.0, phi=0.1, transient_collisions=-1), "transient_collisions"),
])
def test_bad_input_raises_parameter_error_naming_the_parameter(kwargs, word):
    with pytest.raises(ParameterError, match=word):
        sheardiff.simulate(**kwargs)


@pytest.mark.slow
def test_msd_and_green_kubo_agree_in_a_longer_sheared_run():
    r = sheardiff.simulate(St=5.0, phi=0.15, L=20, collisions_per_particle=300, seed=1)
    D, G = np.asarray(r["D"]), np.asarray(r["D_green_kubo_sym"])
    err = np.hypot(np.asarray(r["D_err"]), r.diagnostics["D_green_kubo_err"])
    assert np.all(np.abs(D - G) < 3 * err)
    assert abs(r["energy_balance_residual"]) < 0.03


def test_result_refuses_a_summary_that_breaks_the_contract(sheared):
    s = sheared.summary()
    del s["tau_c"]
    with pytest.raises(ValueError, match="tau_c"):
        Result(s, sheared.values, sheared.outputs)
    # the curves behind the summary are consistent with it: the correlators see every
    # `stride`-th sample, so lag 0 of the VACF is the mean kinetic stress over those samples
    stride = int(round(sheared.gk_lag[1] / (sheared.sample_time[1] - sheared.sample_time[0])))
    assert stride >= 1
    assert np.allclose(sheared.vacf[0], sheared.T_ij_series[::stride].mean(axis=0), rtol=1e-10)
    assert np.allclose(sheared.T_ij_series.mean(axis=0), sheared["T_ij"], rtol=1e-12)


def test_summary_declares_units_for_every_output(sheared):
    ds = sheared.to_xarray()
    for name, var in ds.data_vars.items():
        assert var.attrs.get("units") and var.attrs.get("long_name"), name
    for name, c in ds.coords.items():
        assert c.attrs.get("units") and c.attrs.get("long_name"), name


def test_green_kubo_keys_are_the_whole_tensor_and_its_symmetric_part(sheared):
    s = sheared.summary()
    G, S = np.asarray(s["D_green_kubo"]), np.asarray(s["D_green_kubo_sym"])
    assert np.array_equal(G, np.asarray(s["D_green_kubo_full"]))  # the earlier name, kept as an alias
    assert np.allclose(S, 0.5 * (G + G.T), rtol=0, atol=1e-15)
    assert abs(G[0, 1]) > abs(G[1, 0])  # Eq. (8): the shear term feeds C1 from C2
    # a summary of the earlier layout (symmetric D_green_kubo) reads in the present one
    from sheardiff.result import _green_kubo_layout

    old = {"D_green_kubo": S.tolist(), "D_green_kubo_full": G.tolist()}
    new = _green_kubo_layout(dict(old))
    assert new["D_green_kubo"] == G.tolist() and new["D_green_kubo_sym"] == S.tolist()


def test_summary_gives_eq9_and_its_dense_correction_from_the_runs_own_stress(sheared):
    from sheardiff.theory import diffusion_corrected, diffusion_pure_shear

    s = sheared.summary()
    args = (np.asarray(s["T_ij"]), s["tau_c"], s["inputs"]["tau_p"], s["phi"], s["inputs"]["e"],
            s["inputs"]["shear_rate"])
    assert np.allclose(s["D_eq9"], diffusion_pure_shear(*args), rtol=1e-12)
    assert np.allclose(s["D_eq9_corrected"], diffusion_corrected(*args), rtol=1e-12)
    assert np.asarray(s["D_eq9_corrected"])[1, 1] > np.asarray(s["D_eq9"])[1, 1]


def test_r_diss_multiplies_the_drag_rate_exactly():
    """Sangani et al. (1996): tau_p -> tau_p / R_diss; the same run as St / R_diss, bit for bit."""
    a = sheardiff.simulate(St=7.0, R_diss=2.0, phi=0.2, L=12, collisions_per_particle=20, seed=1).summary()
    b = sheardiff.simulate(St=3.5, phi=0.2, L=12, collisions_per_particle=20, seed=1).summary()
    assert a.pop("R_diss") == 2.0 and "R_diss" not in b
    for s in (a, b):
        s.pop("wall_time_s")
    assert a == b
    with pytest.raises(ParameterError, match="R_diss"):
        sheardiff.simulate(St=7.0, R_diss=0.0, phi=0.2, L=12)


def test_the_run_path_imports_no_xarray_pandas_or_scipy_optimize():
    """A lone run (the API and the CLI's simulate command) leaves xarray, pandas and
    scipy.optimize until they are used (to_xarray, the catalog, the second theory): about
    0.7 s less per process start."""
    import subprocess
    import sys

    code = ("import sys, sheardiff.api, sheardiff.cli.simulate; "
            "print(sorted(m for m in ('xarray', 'pandas', 'scipy.optimize') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out
