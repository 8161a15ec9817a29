"""Runs written as netCDF (for xarray) and VTK (for ParaView) hold the numbers of snapshots.npz."""

import shutil

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
netCDF4 = pytest.importorskip("netCDF4")
meshio = pytest.importorskip("meshio")

import comparisons  # noqa: E402
from comparisons import formats  # noqa: E402
from comparisons.cli import main  # noqa: E402

SHORT = ["--set", "time.t_end=7200", "--set", "time.output_interval=1800", "--quiet"]


@pytest.fixture(scope="module", params=["sph", "dem"])
def run_dir(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param) / "run"
    scene = "straight_coast" if request.param == "sph" else "corner_coast"
    assert main(["run", scene, "--method", request.param, "--out", str(out), "--format", "npz,netcdf,vtk"] + SHORT) == 0
    return out


def test_netcdf_round_trips_the_npz_numbers(run_dir):
    with np.load(run_dir / "snapshots.npz") as npz, xr.open_dataset(run_dir / "snapshots.nc") as ds:
        assert ds.sizes["time"] == len(npz["t"]) == 5 and ds.sizes["particle"] == npz["x"].shape[1]
        np.testing.assert_array_equal(ds["time"].values, npz["t"])
        np.testing.assert_array_equal(ds["area"].values, npz["area"])
        names = [k for k in npz.files if k not in ("t", "area")]
        assert sorted(names) == sorted(ds.data_vars.keys() - {"area"})
        for k in names:
            assert ds[k].dims == ("time", "particle")
            np.testing.assert_array_equal(ds[k].values, npz[k])


def test_every_variable_has_units_and_a_long_name_and_the_parameters_are_attributes(run_dir):
    # What ncdump -h shows, read with the netCDF library itself.
    with netCDF4.Dataset(run_dir / "snapshots.nc") as nc:
        assert set(nc.dimensions) == {"time", "particle"}
        for name, var in nc.variables.items():
            assert "units" in var.ncattrs() and var.getncattr("units"), name
            assert "long_name" in var.ncattrs(), name
        assert nc.getncattr("Conventions").startswith("CF-")
        assert nc.variables["u"].getncattr("standard_name") == "sea_ice_x_velocity"
        method = nc.getncattr("method")
        assert nc.getncattr("physics_rho") == 910.0 and nc.getncattr("wind_speed") == 9.3
        assert f"{method}_dt_s" in nc.ncattrs() or f"{method}_dt" in nc.ncattrs()
        assert '"numerics"' in nc.getncattr("parameters_json")
    if shutil.which("ncdump"):
        import subprocess

        header = subprocess.run(["ncdump", "-h", str(run_dir / "snapshots.nc")], capture_output=True, text=True).stdout
        assert header.count(":units = ") >= len(formats.VARIABLES) - 6


def test_open_run_gives_the_same_dataset_from_either_format(run_dir, tmp_path):
    from_nc = comparisons.open_run(run_dir)
    npz_only = tmp_path / "npz_only"
    npz_only.mkdir()
    for f in ("params.json", "snapshots.npz"):
        shutil.copy(run_dir / f, npz_only / f)
    from_npz = comparisons.open_run(npz_only)
    xr.testing.assert_identical(from_nc, from_npz)


def test_the_pvd_holds_every_output_time_and_opens_with_meshio(run_dir):
    entries = formats.read_pvd(run_dir / "snapshots.pvd")
    with np.load(run_dir / "snapshots.npz") as npz:
        t = npz["t"]
        particles = [e for e in entries if e[1] == 0]
        assert [e[0] for e in particles] == list(t)
        for k, (_, _, path) in enumerate(particles):
            mesh = meshio.read(path)
            np.testing.assert_array_equal(mesh.points[:, 0], npz["x"][k])
            for key in ("radius", "speed", "pressure", "density"):
                assert key in mesh.point_data, key
            np.testing.assert_allclose(mesh.point_data["speed"], np.hypot(npz["u"][k], npz["v"][k]))
            if "r" in npz.files:
                np.testing.assert_array_equal(mesh.point_data["radius"], npz["r"][k])
    coast = {e[2] for e in entries if e[1] == 1}
    assert len(coast) == 1 and len([e for e in entries if e[1] == 1]) == len(t)
    line = meshio.read(coast.pop())
    assert line.cells[0].type == "line" and len(line.cells[0].data) > 10


def test_an_unknown_format_is_refused(capsys):
    assert main(["run", "straight_coast", "--method", "sph", "--format", "npz,hdf5"]) == 2
    assert "--format" in capsys.readouterr().err
