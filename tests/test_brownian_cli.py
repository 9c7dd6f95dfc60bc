"""The command line of the lab-frame Brownian dynamics: ``noise --wall``, ``noise --flow`` with
a flow that has no rotating frame, ``simulate --langevin`` with ``--flow``/``--wall``. The floor
is swimmer A's with a small sphere table put in place of A's (the plumbing is checked here;
the physics in tests/test_brownian.py)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import symswim
from symswim import load_swimmer
from symswim.cli import main
from symswim.fluid import floor as floor_mod
from symswim.fluid.floor import floor_table
from symswim.fluid.flows import with_strain
from symswim.hydro import StrainCouplings
from symswim.shapes import Sphere


@pytest.fixture(scope="module")
def sphere_table():
    return floor_table(Sphere(1.0), gap_range=(0.3, 4.0), n_gaps=5, n_theta=3, n_phi=6,
                       spacing=1.0)


@pytest.fixture
def fake_cache(monkeypatch, sphere_table):
    """Any shape gets the sphere's table: no table of A is built."""
    monkeypatch.setattr(floor_mod, "cached_floor_table", lambda shape, **kw: sphere_table)


def _json(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code in (0, None), err
    return json.loads(out)


_NOISE = ["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--langevin=300", "--json"]


def test_noise_above_the_floor_runs_the_lab_frame_model(fake_cache, capsys):
    d = _json(capsys, _NOISE + ["--wall=-3", "--n=3", "--t-end=40", "--seed=2"])
    assert d["model"] == "lab" and d["success"] and d["n"] == 3
    for key in ("height_min", "height_mean", "drift_velocity", "wall", "mean_v_ax",
                "mean_v_ax_ci", "sin_precession", "langevin", "dt"):
        assert key in d, key
    assert 0 < d["height_min"] <= d["height_mean"] and d["drift_velocity"][2] == 0.0
    assert "switching" not in d
    # the same seed, the same numbers (all but the wall time)
    again = _json(capsys, _NOISE + ["--wall=-3", "--n=3", "--t-end=40", "--seed=2"])
    assert {k: v for k, v in again.items() if k != "seconds"} == \
        {k: v for k, v in d.items() if k != "seconds"}


def test_noise_with_the_axis_along_the_floor(fake_cache, capsys):
    d = _json(capsys, _NOISE + ["--wall=-1.5", "--axis=1,0,0", "--x0=0,0,0.2", "--n=2",
                                "--t-end=20"])
    assert d["axis"] == [1.0, 0.0, 0.0] and d["height_min"] > 0


def test_noise_in_a_shear_flow_runs_the_lab_frame_model(tmp_path, capsys):
    """A shear flow keeps no rotating frame: the lab-frame model, with the flow's response
    (here a swimmer with zero strain couplings: the flow carries it and turns it)."""
    zero = StrainCouplings(success=True, message="", matrix=np.zeros((6, 5)),
                           error_estimate=0.0, errors={}, reference_point=np.zeros(3),
                           size=math.nan, levels=())
    path = tmp_path / "A0.toml"
    with_strain(load_swimmer("A"), zero).save(path)
    argv = ["noise", str(path), "--Ma=0.015", "--cos-psi=0.01", "--langevin=300", "--n=4",
            "--t-end=60", "--json"]
    d = _json(capsys, argv + ["--flow=shear:0.01", "--x0=0,1,0"])
    assert d["model"] == "lab" and d["flow"] == "shear:0.01" and "height_min" not in d
    # u = 0.01 y e_x carries it along x at about 0.01 per unit y
    assert d["mean_velocity"][0] == pytest.approx(0.01, abs=2e-3)
    # a chamber keeps its rotating-frame model
    d = _json(capsys, argv + ["--flow=rotation:0.005"])
    assert "model" not in d and "Ma_shifted" in d


def test_simulate_langevin_above_the_floor_and_in_a_flow(fake_cache, capsys):
    base = ["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=30",
            "--langevin=300", "--json"]
    d = _json(capsys, base + ["--wall=-3"])
    assert d["model"] == "lab" and d["langevin"] == 300.0 and d["steps"] > 0
    for key in ("height_min", "height_final", "gap_min", "drift_velocity", "mean_velocity",
                "q_final", "x_final"):
        assert key in d, key
    d = _json(capsys, base + ["--flow=uniform:0,0,0.01"])
    assert d["model"] == "lab" and d["U"] == [0.0, 0.0, 0.01]
    assert d["mean_velocity"][2] == pytest.approx(0.01, abs=3e-3)


def test_gravity_takes_noise_and_simulate_to_the_lab_frame_model(capsys):
    """The rotating-frame Langevin model has no loads: with --gamma/--eps-b both commands run
    the lab-frame model (before, simulate --langevin dropped the loads silently). A heavy A
    (gamma 0.01, twice the fluid's density) sinks: its mean velocity points down."""
    heavy = ["--langevin=300", "--gamma=0.01", "--eps-b=-0.5", "--json"]
    d = _json(capsys, ["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=4", "--t-end=100"]
              + heavy)
    assert d["model"] == "lab" and d["gamma"] == 0.01
    assert d["mean_velocity_ci"][2][1] < 0
    d = _json(capsys, ["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1",
                       "--t-end=50"] + heavy)
    assert d["model"] == "lab" and d["eps_b"] == -0.5


def test_simulate_langevin_takes_the_driving_by_field_and_frequency(capsys):
    """``--field --frequency`` instead of ``--Ma`` (it was an internal error with --langevin)."""
    abf = Path(symswim.__file__).parent / "problems" / "groups" / "swimmers" / "A_abf.toml"
    d = _json(capsys, ["simulate", str(abf), "--field=5mT",
                       "--frequency=10Hz", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=10",
                       "--langevin=300", "--json"])
    assert d["success"] and d["Ma"] > 0
