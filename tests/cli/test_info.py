"""`sheardiff info RUN.nc`: the stored run's summary table; a missing, unreadable or foreign file
is one line on stderr and exit status 2."""
import pytest
import xarray as xr
from click.testing import CliRunner

from sheardiff.cli import main

pytestmark = pytest.mark.filterwarnings("ignore:nopython is set for njit:RuntimeWarning")


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("info") / "run.nc"
    res = CliRunner().invoke(main, ["simulate", "--St", "5", "--phi", "0.15", "--L", "12", "--collisions-per-particle",
                                    "20", "--dt-rule", "paper", "-q", "--out", str(out)])
    assert res.exit_code == 0, res.output
    return out


def test_info_prints_the_same_table_as_simulate(run_file):
    from sheardiff.cli.simulate import format_summary
    from sheardiff.result import Result

    res = CliRunner().invoke(main, ["info", str(run_file)])
    assert res.exit_code == 0, res.output
    with xr.open_dataset(run_file) as ds:
        table = format_summary(Result.from_xarray(ds.load()))
    assert res.stdout.startswith(table)
    assert "profiles across x2" in res.stdout and "sheardiff" in res.stdout.splitlines()[-1]


def test_info_is_listed_in_the_help():
    res = CliRunner().invoke(main, ["--help"])
    assert "info" in res.output


@pytest.mark.parametrize("content", [None, b"not netcdf", "foreign"])
def test_info_on_a_bad_file_is_one_line_and_exit_2(tmp_path, content):
    path = tmp_path / "bad.nc"
    if content == "foreign":
        xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(path)
    elif content is not None:
        path.write_bytes(content)
    res = CliRunner().invoke(main, ["info", str(path)])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: RUN:") and "bad.nc" in lines[0]
