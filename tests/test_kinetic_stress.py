"""The kinetic stress sampler's errors: T's own blocking error and its plateau flag."""
from types import SimpleNamespace

import numpy as np

from sheardiff.analysis.blocking import block_average
from sheardiff.figures.data import temperature_error
from sheardiff.samplers import Frame, KineticStress

N = 400


def _frames(scales, seed=0):
    """Frames whose peculiar velocities share one scale per sample: the components of T_ij(t)
    fluctuate together, as the temperature does in a run."""
    rng = np.random.default_rng(seed)
    out = []
    for k, a in enumerate(scales):
        C = rng.normal(0.0, 1.0, (N, 3)) * a
        out.append(Frame(time=0.1 * k, C=C, disp=np.zeros((N, 3)), n_collisions=k, virial=np.zeros((3, 3)),
                         energy_loss=0.0, x=None))
    return out


def _ar1(n, rho, seed=1):
    rng = np.random.default_rng(seed)
    z = np.empty(n)
    z[0] = rng.normal()
    for k in range(1, n):
        z[k] = rho * z[k - 1] + np.sqrt(1.0 - rho * rho) * rng.normal()
    return 1.0 + 0.1 * z


def _finish(frames):
    sampler = KineticStress()
    ctx = SimpleNamespace(params=SimpleNamespace(N=N))
    sampler.start(frames[0], ctx)
    for f in frames[1:]:
        sampler.sample(f)
    return sampler.finish(frames[-1], ctx, {})


def test_the_error_of_T_is_the_blocking_of_its_own_series_not_of_independent_components():
    """T_err is block_average of tr T_ij(t)/3; with the components fluctuating together it is
    about sqrt(3) larger than the root of the summed squared component errors over 3 (the rule of
    the figures before 0.6.6, still used for runs without T_err)."""
    out = _finish(_frames(_ar1(1024, 0.9)))
    trace = np.trace(out["T_ij"], axis1=1, axis2=2) / 3.0
    mean, err = block_average(trace)
    assert out["T_err"] == err and abs(out["T"] - mean) < 1e-12 * mean
    independent = np.sqrt(sum(out["T_ij_err"][k, k] ** 2 for k in range(3))) / 3.0
    assert 1.4 < out["T_err"] / independent < 2.0
    row = {"T_err": out["T_err"], **{f"T_ij_err_{k}{k}": out["T_ij_err"][k - 1, k - 1] for k in (1, 2, 3)}}
    assert temperature_error(row) == out["T_err"]
    del row["T_err"]
    assert temperature_error(row) == independent


def test_the_plateau_flag_says_whether_the_window_holds_enough_correlation_times():
    """White noise over 2048 samples reaches its blocking plateau; a series whose correlation time
    (rho = 0.995: 400 samples) is a third of the window does not, and then its error is below the
    exact standard error of an AR(1) mean."""
    white = _finish(_frames(_ar1(2048, 0.0)))
    assert white["T_err_plateau"] == 1
    n, rho = 1200, 0.995
    slow = _finish(_frames(_ar1(n, rho)))
    assert slow["T_err_plateau"] == 0
    # T(t) = a(t)^2 <g^2> with a = 1 + 0.1 z: std 0.2; the standard error of an AR(1) mean
    exact = 0.2 * np.sqrt((1 + rho) / ((1 - rho) * n))
    assert slow["T_err"] < 0.8 * exact


def test_a_run_reports_T_err_and_the_cli_says_when_it_is_a_lower_bound():
    import sheardiff
    from sheardiff.cli.simulate import format_summary

    r = sheardiff.simulate(St=5.0, phi=0.15, L=12.0, collisions_per_particle=20.0, seed=2)
    s = r.summary()
    trace = np.trace(np.asarray(r.to_xarray()["T_ij"].values), axis1=1, axis2=2) / 3.0
    assert s["T_err"] == block_average(trace)[1] > 0 and s["T_err_plateau"] in (0, 1)
    text = format_summary(r)
    assert "(T = " in text and " +- " in text.split("(T = ")[1].split(")")[0]
    assert ("a lower bound" in text) == (s["T_err_plateau"] == 0)
