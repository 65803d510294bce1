"""CF-style metadata of a run file: every variable and coordinate has ``units`` and
``long_name`` (from the samplers' declarations), also after a netCDF round trip; the global
attributes name the code version and the paper."""
import warnings

import pytest
import xarray as xr

import sheardiff
from sheardiff.result import Result
from sheardiff.samplers import COORDS, default_samplers
from sheardiff.simulation import RUN_OUTPUTS
from sheardiff.spec import RunControl

pytestmark = pytest.mark.filterwarnings("ignore:nopython is set for njit:RuntimeWarning")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = sheardiff.simulate(St=3.5, phi=0.2, L=12, collisions_per_particle=20, seed=0, dt_rule="paper")
    path = tmp_path_factory.mktemp("meta") / "run.nc"
    res.to_xarray().to_netcdf(path)
    with xr.open_dataset(path) as ds:
        return res, ds.load()


def test_every_declared_output_has_units_long_name_and_known_dims():
    outputs = list(RUN_OUTPUTS) + [o for s in default_samplers(RunControl()) for o in s.outputs]
    names = [o.name for o in outputs]
    assert len(names) == len(set(names)), "an output is declared twice"
    for o in outputs:
        assert o.units.strip() and o.long_name.strip(), o.name
        assert all(d in COORDS for d in o.dims), o.name
    for c in COORDS.values():
        assert c.units.strip() and c.long_name.strip(), c.name


@pytest.mark.parametrize("which", ["in memory", "netCDF"])
def test_every_variable_and_coordinate_has_units_and_long_name(dataset, which):
    res, stored = dataset
    ds = res.to_xarray() if which == "in memory" else stored
    assert len(ds.data_vars) > 10 and "x2_bin" in ds.coords and "density_profile" in ds
    for name in list(ds.data_vars) + list(ds.coords):
        attrs = ds[name].attrs
        assert str(attrs.get("units", "")).strip(), f"{name} has no units"
        assert str(attrs.get("long_name", "")).strip(), f"{name} has no long_name"


def test_global_attributes_carry_the_code_version_and_the_paper(dataset):
    _, ds = dataset
    assert ds.attrs["code_version"] == sheardiff.__version__
    assert sheardiff.__version__ in ds.attrs["source"]
    assert "Shear-induced self-diffusion of inertial particles" in ds.attrs["references"]
    assert ds.attrs["Conventions"].startswith("CF-")
    assert Result.from_xarray(ds).summary()["homogeneous"] in (0.0, 1.0)
