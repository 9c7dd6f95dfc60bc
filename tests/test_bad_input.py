"""Issue 13: every bad input is one line on stderr and exit code 2, never a traceback, an
"internal error", a hang or a silent wrong answer. One table over the commands; each row names
the input and a fragment of the expected message. Inputs that need a file get it from the
``files`` fixture (made in a temporary folder)."""

from __future__ import annotations

import struct

import badinput
import numpy as np
import pytest

import symswim
from symswim.cli import main
from symswim.shapes import write_obj


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    (d / "empty.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 0))
    (d / "ragged.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1\nv 0 0 1\n"
                                  "f 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n")
    (d / "zero_index.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                      "f 0 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n")
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    write_obj(d / "tet.obj", v, f)
    (d / "latin1.csv").write_bytes(b"cos_psi,Ma\n\xff,0.1\n")
    (d / "iso.toml").write_text('name = "iso"\nsource = "M22 = I, M12 = 0"\n'
                                'magnetisation = [0, 0, 1]\n[mobility]\n'
                                'M12 = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]\n'
                                'M22 = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n')
    (d / "file.txt").write_text("")
    A = symswim.load_swimmer("A")
    blocks = "\n".join(f"{n} = {(np.array(b) * 1e-300).tolist()}"
                       for n, b in zip(("D11", "D12", "D22"), A.drag))
    (d / "tiny.toml").write_text('name = "tiny"\nsource = "A scaled by 1e-300"\n'
                                 'magnetisation = [1, 0, 0]\nsymmetrise = true\n[drag]\n'
                                 + blocks + "\n")
    (d / "bool.toml").write_text(_iso("M22 = [[true, 0, 0], [0, 1, 0], [0, 0, 1]]"))
    (d / "bigint.toml").write_text(_iso("M22 = [[1" + "0" * 330 + ", 0, 0], [0, 1, 0], "
                                        "[0, 0, 1]]"))
    (d / "latin1.toml").write_bytes(b'name = "\xff"\n')
    (d / "magbool.toml").write_text(_iso("M22 = [[1, 0, 0], [0, 2, 0], [0, 0, 3]]")
                                    .replace("[0, 0, 1]\n[mobility]", "[true, 0, 1]\n"
                                             "[mobility]"))
    (d / "swdir").mkdir()
    shipped_A = (files_root() / "swimmers" / "A.toml").read_text()
    (d / "phys.toml").write_text(shipped_A + '\n[physical]\nlength = "5 um"\nmoment = 1e-12\n'
                                 'viscosity = 1e-3\n')
    (d / "neglen.toml").write_text(shipped_A + "\n[physical]\nlength = -5e-6\nmoment = 1e-12\n")
    (d / "wrongdim.toml").write_text(shipped_A + '\n[physical]\nlength = "5 mT"\n'
                                     'moment = 1e-12\n')
    (d / "norate.toml").write_text('name = "r"\nsource = "test"\nfield_max = "1 mT"\n'
                                   'frequency_max = "10 Hz"\n')
    (d / "header.csv").write_text("Ma,cos_psi\n")
    (d / "ab.csv").write_text("a,b\n1,2,3\n")
    (d / "broken.toml").write_text("nonsense = [\n")
    (d / "group_missing.toml").write_text('[[swimmer]]\nfile = "nonexistent"\n')
    (d / "group_one.toml").write_text('[[swimmer]]\nfile = "A"\n')
    (d / "nofamily.toml").write_text('name = "x"\n')
    for area in badinput.areas():
        if hasattr(area, "make_files"):
            area.make_files(d)
    return d


def files_root():
    from importlib.resources import files

    return files("symswim.problems")


def _iso(m22_line):
    return ('name = "x"\nsource = "test"\nmagnetisation = [0, 0, 1]\n[mobility]\n'
            'M12 = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]\n' + m22_line + "\n")


CASES = [
    # hydro mesh: degenerate files and out-of-range geometry (were "internal error")
    (["hydro", "mesh", "{d}/empty.stl"], "binary STL with 0 triangles"),
    (["hydro", "mesh", "{d}/ragged.obj"], "bad vertex line"),
    (["hydro", "mesh", "{d}/zero_index.obj"], "bad face line"),
    (["hydro", "mesh", "{d}/tet.obj", "--scale=1e200"], "exceed 1e30"),
    (["hydro", "mesh", "{d}/tet.obj", "--scale=1e-200", "--panels=64"], "units of l"),
    (["hydro", "mesh", "{d}/tet.obj", "--reference-point=1e300,0,0", "--panels=64"],
     "reference point"),
    (["hydro", "mesh", "{d}/tet.obj", "--reference-point=1e7,0,0", "--panels=64",
      "--max-panels=64"], "1e6 body sizes"),
    # resource guards: refuse before allocating, and name the option that raises the limit
    (["hydro", "mesh", "{d}/tet.obj", "--panels=100000", "--max-panels=100000"],
     "--max-panels"),
    (["regimes", "A", "--n-Ma=100000", "--n-cos-psi=100000"], "--n-Ma / --n-cos-psi"),
    # negative seeds were an internal error
    (["basins", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=10", "--seed=-1"], "must be >= 0"),
    (["periodic", "A", "--from-hopf", "--seed=-1"], "must be >= 0"),
    (["identify", "--stepout", "{d}/latin1.csv", "--seed=-1"], "must be >= 0"),
    # runs that would not finish or not fit
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=1e300"],
     "lower --t-end"),
    (["basins", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=30000000"], "lower --n"),
    # transitions
    (["transition", "A", "--Ma=0.05", "--cos-psi=0.01", "--to", "faster"],
     "no relative equilibrium exists at Ma = 0.05"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster",
      "--cos-psi-bounds=0.05,0.1"], "outside the bounds"),
    # swimmer files
    (["invariants", "{d}/tiny.toml"], "non-dimensional"),
    (["invariants", "{d}/bool.toml"], "not true/false"),
    (["invariants", "{d}/magbool.toml"], "not true/false"),
    (["invariants", "{d}/bigint.toml"], "too large for a float"),
    (["invariants", "{d}/latin1.toml"], "not UTF-8"),
    (["invariants", "{d}/swdir"], "is a directory"),
    (["invariants", "A", "--magnetisation=1e400,0,0"], "non-finite"),
    # a bound on cos psi that would be silently ignored
    (["optimise", "driving", "A", "--cos-psi-min=0.1"], "add --psi-free"),
    (["optimise", "driving", "A", "--psi-free", "--cos-psi-min=0.5", "--cos-psi-max=0.1"],
     "--cos-psi-min <= --cos-psi-max"),
    # files that are not UTF-8
    (["identify", "--stepout", "{d}/latin1.csv"], "not UTF-8"),
    # outputs checked before the work
    (["regimes", "A", "--npz", "{d}/missing/r.npz"], "does not exist"),
    (["regimes", "A", "--npz", "{d}/r.dat"], "must end in .npz"),
    (["regimes", "A", "--plot", "{d}/r.unknown"], "figure format"),
    (["regimes", "A", "--plot", "{d}/r"], "got none"),
    (["regimes", "A", "--plot", "{d}"], "it is a folder"),
    (["chart", "A", "--Ma=0.015", "--cos-psi=0.01", "--plot", "{d}/c.bmpx"], "figure format"),
    (["reproduce", "--out", "{d}/file.txt", "--only", "shapes"], "it is a file"),
    (["hydro", "helix", "--helix-radius=0.7158", "--pitch=1.3789", "--arc-length=7.0566",
      "--section-radius=0.3343", "--out", "{d}/missing/x.toml"], "does not exist"),
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=10",
      "--plot", "{d}/p.xyz"], "figure format"),
    (["hydro", "helix", "--helix-radius=0.7158", "--pitch=1.3789", "--arc-length=7.0566",
      "--section-radius=0.3343", "--panels=200000", "--max-panels=200000"], "--max-panels"),

    # --- round 2: parameters and options of every command (issue 13's table, extended) ---
    # the driving: Ma, cos psi, the field and frequency with units
    (["equilibria", "A", "--Ma=-1", "--cos-psi=0"], "Ma must be >= 0"),
    (["equilibria", "A", "--Ma=nan", "--cos-psi=0"], "not a finite number"),
    (["equilibria", "A", "--Ma=0.01", "--cos-psi=1.5"], "cos psi must lie in [-1, 1]"),
    (["equilibria", "A", "--Ma=0.01", "--cos-psi=inf"], "not a finite number"),
    (["equilibria", "A", "--Ma=0.01"], "required: --cos-psi"),
    (["equilibria", "A", "--field=1e-3", "--frequency=10", "--cos-psi=0"], "no [physical] table"),
    (["equilibria", "{d}/phys.toml", "--field=2parsec", "--frequency=80Hz", "--cos-psi=0"],
     "is not a field"),
    (["equilibria", "{d}/phys.toml", "--field=2mT", "--frequency=80mT", "--cos-psi=0"],
     "is not a frequency"),
    (["equilibria", "{d}/phys.toml", "--field=-2mT", "--frequency=80Hz", "--cos-psi=0"],
     "field must be positive"),
    (["equilibria", "{d}/phys.toml", "--field=2mT", "--cos-psi=0"], "go together"),
    (["equilibria", "{d}/phys.toml", "--field=2mT", "--frequency=80Hz", "--Ma=0.01",
      "--cos-psi=0"], "not all three"),
    # the swimmer and its magnetisation
    (["equilibria", "A", "--Ma=0.01", "--cos-psi=0", "--magnetisation=0,0,0"],
     "magnetisation is zero"),
    (["equilibria", "A", "--Ma=0.01", "--cos-psi=0", "--magnetisation=1,2"], "X,Y,Z or a name"),
    (["equilibria", "nonexistent", "--Ma=0.01", "--cos-psi=0"], "no swimmer file"),
    (["equilibria", "{d}/broken.toml", "--Ma=0.01", "--cos-psi=0"], "not valid TOML"),
    (["equilibria", "{d}/neglen.toml", "--Ma=0.01", "--cos-psi=0"], "length must be positive"),
    (["equilibria", "{d}/wrongdim.toml", "--Ma=0.01", "--cos-psi=0"], "is not a length"),
    # gravity and buoyancy options (loads)
    (["equilibria", "A", "--Ma=0.01", "--cos-psi=0", "--gamma=-1"], "--gamma must be >= 0"),
    (["equilibria", "A", "--Ma=0.01", "--cos-psi=0", "--eps-b=-1"], "must be > -1"),
    (["equilibria", "A", "--Ma=0.01", "--cos-psi=0", "--com-offset=1,2"],
     "3 comma-separated numbers"),
    (["equilibria", "A", "--Ma=0.01", "--cos-psi=0", "--gravity=nan,0,0"],
     "3 comma-separated numbers"),
    # simulate: start, tolerances, windows, Langevin noise
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,0", "--t-end=10"],
     "must not be zero"),
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=1,0,0", "--t-end=10"],
     "4 comma-separated numbers"),
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=1,0,0,0", "--t-end=-5"],
     "t_end must be finite and > 0"),
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=1,0,0,0", "--t-end=10",
      "--rtol=0"], "--rtol must be > 0"),
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=1,0,0,0", "--t-end=10",
      "--rtol=2"], "must be < 1"),
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=1,0,0,0", "--t-end=10",
      "--atol=-1"], "--atol must be > 0"),
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=1,0,0,0", "--t-end=10",
      "--window=-1"], "window must lie in [0, t_end)"),
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=1,0,0,0", "--t-end=10",
      "--langevin=-1"], "--langevin must be > 0"),
    (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--langevin=10", "--seed=-3"],
     "must be >= 0"),
    # basins
    (["basins", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=0"], "must be >= 1"),
    (["basins", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=10", "--t-end=0"],
     "t_end must be finite and > 0"),
    (["basins", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=10", "--rtol=1"], "must be < 1"),
    # noise (Langevin dynamics)
    (["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--langevin=0"], "--langevin must be > 0"),
    (["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--langevin=100", "--dt=0"],
     "--dt must be > 0"),
    (["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--langevin=100", "--t-end=10",
      "--burn-in=20"], "--burn-in must lie in [0, t_end)"),
    (["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--langevin=100", "--core-radius=-1"],
     "--core-radius must lie in (0, 1.5)"),
    (["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--langevin=100", "--n=100000000",
      "--t-end=1e9"], "memory bound"),
    (["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--langevin=100", "--plot={d}/x.foo"],
     "figure format"),
    # protocols, rigs and units
    (["protocol", "constant", "A", "--field=1mT", "--frequency=1Hz", "--cos-psi=0",
      "--duration=1s", "--out={d}/p.csv"], "no [physical] table"),
    (["protocol", "constant", "{d}/phys.toml", "--field=1mT", "--frequency=-1Hz", "--cos-psi=0",
      "--duration=1s", "--out={d}/p.csv"], "frequency must be non-negative"),
    (["protocol", "constant", "{d}/phys.toml", "--field=1mT", "--frequency=1Hz", "--cos-psi=0",
      "--duration=-1s", "--out={d}/p.csv"], "time must be positive"),
    (["protocol", "constant", "{d}/phys.toml", "--field=1mT", "--frequency=1Hz", "--cos-psi=2",
      "--duration=1s", "--out={d}/p.csv"], "cos psi must lie in [-1, 1]"),
    (["protocol", "constant", "{d}/phys.toml", "--field=1mT", "--frequency=1Hz", "--cos-psi=0",
      "--duration=1e9s", "--sample-rate=1e9Hz", "--out={d}/p.csv"],
     "lower the duration or the sample rate"),
    (["protocol", "constant", "{d}/phys.toml", "--field=1mT", "--frequency=1Hz", "--cos-psi=0",
      "--duration=1s", "--rig=nonexistent", "--out={d}/p.csv"], "no rig file"),
    (["protocol", "constant", "{d}/phys.toml", "--field=1mT", "--frequency=1Hz", "--cos-psi=0",
      "--duration=1s", "--rig={d}/norate.toml", "--out={d}/p.csv"], "lacks sample_rate"),
    (["protocol", "constant", "{d}/phys.toml", "--field=100mT", "--frequency=1Hz",
      "--cos-psi=0", "--duration=1s", "--rig=helmholtz-12mT", "--out={d}/p.csv"],
     "exceeds rig"),
    (["protocol", "constant", "{d}/phys.toml", "--field=1mT", "--frequency=1Hz", "--cos-psi=0",
      "--duration=1s", "--out={d}"], "it is a folder"),
    (["protocol", "simulate", "{d}/nonexistent.csv", "A"], "cannot read"),
    (["protocol", "simulate", "{d}/ab.csv", "A"], "expected the header"),
    # rig-limited design
    (["optimise", "driving", "A", "--field-max=1e-3"], "needs both --field-max and"),
    (["optimise", "driving", "{d}/phys.toml", "--field-max=1Hz", "--frequency-max=1Hz"],
     "is not a field"),
    (["optimise", "driving", "{d}/phys.toml", "--rig=helmholtz-12mT", "--field=100mT"],
     "does not combine"),
    (["optimise", "driving", "A", "--margin=-1"], "--margin must be >= 0"),
    (["optimise", "driving", "A", "--Ma-min=0.1", "--Ma-max=0.01"], "0 <= lo <= hi"),
    (["optimise", "driving", "A", "--cos-psi=3"], "cos psi must be in [-1, 1]"),
    (["optimise", "design", "A", "--margins=abc"], "not a number"),
    # chart, regimes
    (["chart", "A", "--Ma=0.015", "--cos-psi=2", "--plot={d}/c.png"],
     "cos psi must lie in [-1, 1]"),
    (["regimes", "A", "--Ma-range", "0.1", "0.01"], "LO < HI"),
    (["regimes", "A", "--cos-psi-range", "-2", "1"], "must lie in [-1, 1]"),
    (["regimes", "A", "--n-Ma=1"], "must be >= 2"),
    (["regimes", "A", "--mark", "0.1", "5"], "cos psi in [-1, 1]"),
    # periodic orbits
    (["periodic", "A", "--from-hopf", "--n-intervals=1"], "--n-intervals must be >= 4"),
    (["periodic", "A", "--from-hopf", "--T-max-factor=-1"], "--T-max-factor must be > 1"),
    (["periodic", "A", "--from-simulation", "--Ma=0.015"], "needs --Ma and --cos-psi"),
    (["periodic", "A", "--from-hopf", "--curve=99"], "Hopf curves"),
    # hydrodynamics from geometry
    (["hydro", "helix", "--helix-radius=-1", "--pitch=1", "--arc-length=7",
      "--section-radius=0.3"], "helix radius must be positive"),
    (["hydro", "helix", "--helix-radius=0.7", "--pitch=1", "--arc-length=7",
      "--section-radius=5"], "self-intersects"),
    (["hydro", "helix", "--helix-radius=0.7", "--pitch=1", "--arc-length=7",
      "--section-radius=0.3", "--tolerance=0"], "tolerance must be positive"),
    (["hydro", "helix", "--helix-radius=0.7", "--pitch=1", "--arc-length=7",
      "--section-radius=0.3", "--magnetisation=0,0,0"], "must not be zero"),
    (["hydro", "helix", "--helix-radius=0.7", "--pitch=1", "--arc-length=7",
      "--section-radius=0.3", "--name="], "--name must not be empty"),
    (["hydro", "helix", "--helix-radius=0.7", "--pitch=1", "--arc-length=7",
      "--section-radius=0.3", "--viscosity=-1"], "viscosity must be positive"),
    (["hydro", "beads", "--centres=0,0,0", "--radii=1,2"], "1 bead centres but 2 radii"),
    (["hydro", "beads", "--centres=0,0,0;0,0,1", "--radii=1,1"], "overlap"),
    (["hydro", "beads", "--three-bead=500"], "[60, 180] degrees"),
    # identification from data
    (["identify", "--stepout", "{d}/nonexistent.csv"], "cannot read step-out file"),
    (["identify", "--stepout", "{d}/ab.csv"], "needs the header columns"),
    (["identify", "--stepout", "{d}/header.csv"], "has a header but no data"),
    (["identify", "--stepout", "{d}/header.csv", "--confidence=1.5"], "must lie in (0, 1)"),
    # sweeps
    (["sweep", "{d}/nonexistent.toml", "--out", "{d}/o"], "sweep spec not found"),
    (["sweep", "{d}/broken.toml", "--out", "{d}/o"], "invalid TOML"),
    (["sweep", "{d}/nofamily.toml", "--out", "{d}/o"], "no family"),
    (["sweep", "{d}/nofamily.toml", "--out", "{d}/o", "--workers=0"], "must be >= 1"),
    (["sweep", "--report", "{d}/nonexistent"], "not a folder"),
    # reproduce
    (["reproduce", "--only", "nonexistent"], "unknown item(s) nonexistent"),
    # transitions and feedback
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--N=0"],
     "must be >= 1"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster",
      "--Ma-bounds=0.1,0.01"], "bad bounds"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster",
      "--objective=effort", "--T=-1"], "needs a fixed T > 0"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--feedback",
      "--sample=0"], "--sample must be > 0"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--feedback",
      "--sample=10", "--delay=-1"], "--delay must be >= 0"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--feedback",
      "--sample=10", "--noise=-1"], "--noise must be in [0, 1] rad"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--feedback",
      "--sample=10", "--perturb=0.1"], "--perturb must be"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--sample=10"],
     "--sample needs --feedback"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster",
      "--protocol={d}/p.csv"], "--protocol needs --field"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--T=-1"],
     "--T is the fixed duration of --objective effort"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster",
      "--rig=helmholtz-12mT"], "add --protocol"),
    (["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--hold=5s"],
     "--hold: only used for the exported field protocol"),
    # groups of swimmers
    (["group", "map", "{d}/group_missing.toml"], "no swimmer file"),
    (["group", "map", "{d}/broken.toml"], "not valid TOML"),
    (["group", "map", "{d}/latin1.toml"], "not UTF-8"),      # was an internal error
    (["group", "map", "{d}/swdir"], "is a directory, not a group file"),
    (["group", "optimise", "{d}/group_one.toml", "--signs=+,-"], "comma-separated signs"),
    (["group", "steer", "{d}/group_one.toml", "--targets=nan"], "comma-separated numbers"),
    (["group", "steer", "{d}/group_one.toml", "--targets=1", "--tol=-1"], "--tol must be > 0"),
    # the explorer (refused before the server starts)
    (["explore", "A", "--port=99999"], "must be in [0, 65535]"),
    (["explore", "nonexistent"], "no swimmer file"),
    # near a wall (issue 30): a height at or below contact, a non-finite tilt
    (["hydro", "beads", "--centres=0,0,0", "--radii=1", "--wall-height=1", "--panels=64"],
     "the body would cut the wall"),
    (["hydro", "beads", "--centres=0,0,0", "--radii=1", "--wall-height=-2", "--panels=64"],
     "the wall height must be positive"),
    (["hydro", "beads", "--centres=0,0,0", "--radii=1", "--wall-height=2", "--tilt=nan"],
     "--tilt: not a finite number"),
    (["hydro", "beads", "--centres=0,0,0", "--radii=1", "--tilt=10"],
     "--tilt goes with --wall-height"),
    # flows (issue 29): negative or non-finite rates, an unknown kind, no strain couplings
    (["flow", "orbit", "A", "--shear=-1"], "the shear rate must be a non-negative finite"),
    (["flow", "orbit", "A", "--shear=nan"], "the shear rate must be a non-negative finite"),
    (["flow", "orbit", "A", "--flow=rotation:-2"], "the rotation rate must be a non-negative"),
    (["flow", "orbit", "A", "--flow=shear:inf"], "the shear rate must be a non-negative finite"),
    (["flow", "orbit", "A", "--flow=vortex:1"], "unknown flow kind 'vortex'"),
    (["flow", "orbit", "A", "--shear=1"], "make them with symswim hydro ... --strain"),
    (["flow", "orbit", "{d}/iso.toml", "--shear=1"], "no [strain] table"),
    (["hydro", "spheroid", "--aspect=-2"], "the aspect ratio must be a positive finite"),
    (["hydro", "spheroid", "--aspect=2", "--strain", "--wall-height=3", "--panels=64"],
     "unbounded fluid only"),
]


# the rows of this file, then those of every area module of tests/badinput/
CASES = CASES + [row for area in badinput.areas() for row in area.CASES]


@pytest.mark.parametrize("argv, fragment", CASES, ids=[" ".join(c[0][:3]) + f" #{i}"
                                                       for i, c in enumerate(CASES)])
def test_bad_input_is_one_line_and_exit_2(files, capsys, argv, fragment):
    code = main([a.format(d=files) for a in argv])
    out, err = capsys.readouterr()
    assert code == 2, (code, err)
    assert err.count("\n") == 1, err
    assert "Traceback" not in err and "internal error" not in err
    assert fragment in err, err


def test_the_memory_limit_can_be_set(monkeypatch, files, capsys):
    """``SYMSWIM_MEMORY_LIMIT`` lowers the limit; the guard then refuses a small solve."""
    monkeypatch.setenv("SYMSWIM_MEMORY_LIMIT", "1000")
    code = main(["hydro", "mesh", str(files / "tet.obj"), "--panels=64", "--max-panels=64"])
    _, err = capsys.readouterr()
    assert code == 2 and "SYMSWIM_MEMORY_LIMIT" in err and err.count("\n") == 1


def test_a_continuum_of_equilibria_is_said_on_the_cli(files, capsys):
    """Issue 13: M22 = I, M12 = 0 has a continuum at cos psi = 0 (was "0 equilibria")."""
    import json

    code = main(["equilibria", str(files / "iso.toml"), "--Ma=0.5", "--cos-psi=0", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["continuum"] and d["degenerate"] and "continuum" in d["message"]
    code = main(["equilibria", str(files / "iso.toml"), "--Ma=0.5", "--cos-psi=0"])
    out = capsys.readouterr().out
    assert code == 0 and "a continuum of equilibria" in out
    code = main(["invariants", str(files / "iso.toml")])
    assert "sigma1 = sigma2" in capsys.readouterr().out


def test_overflowing_magnetisation_is_normalised_safely(capsys):
    """Issue 13: (1e200, 1e200, 0) is the direction (1, 1, 0)/sqrt 2 (was: 0 equilibria)."""
    import json

    outs = []
    for m in ("1e200,1e200,0", "1,1,0", "1e-200,1e-200,0"):
        assert main(["equilibria", "A", f"--magnetisation={m}", "--Ma=0.015",
                     "--cos-psi=0.01", "--json"]) == 0
        outs.append(json.loads(capsys.readouterr().out))
    assert outs[0]["count"] == outs[1]["count"] == outs[2]["count"] > 0
    np.testing.assert_allclose(outs[0]["magnetisation"], outs[1]["magnetisation"], atol=1e-15)


def test_a_local_file_named_like_a_shipped_swimmer_is_refused(tmp_path, monkeypatch, capsys):
    (tmp_path / "A").write_text(_iso("M22 = [[1, 0, 0], [0, 2, 0], [0, 0, 3]]"))
    monkeypatch.chdir(tmp_path)
    assert main(["invariants", "A"]) == 2
    err = capsys.readouterr().err
    assert "both a shipped swimmer and a file" in err and err.count("\n") == 1
    assert main(["invariants", "./A"]) == 0


def test_huge_q0_is_normalised_not_a_hang(capsys):
    import json

    assert main(["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=1e300,1e300,0,0",
                 "--t-end=10", "--json"]) == 0
    big = json.loads(capsys.readouterr().out)
    assert main(["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=1,1,0,0",
                 "--t-end=10", "--json"]) == 0
    small = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(big["q_final"], small["q_final"], atol=1e-12)


def test_warnings_are_one_line(tmp_path):
    """Issue 13: warnings raised during a run are gathered into one stderr line (run as a user
    does, outside pytest's warnings-as-errors)."""
    import subprocess
    import sys

    f = tmp_path / "asym.toml"
    f.write_text('name = "asym"\nsource = "test"\nmagnetisation = [0, 1, 1]\n[mobility]\n'
                 'M12 = [[0, 0, -0.0013], [0, 0, 0], [-0.0013, 0, 0]]\n'
                 'M22 = [[0.1190, 1e-6, 0], [0, 0.1360, 0], [0, 0, 0.2086]]\n')
    p = subprocess.run([sys.executable, "-m", "symswim", "equilibria", str(f), "--Ma=0.1",
                        "--cos-psi=0"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0
    assert p.stderr.count("\n") == 1 and p.stderr.startswith("symswim: warning: ")
    assert "symmetrised" in p.stderr


# --- the Python API: the same promise as documented exceptions (InputError, a ValueError) ---

def _api_cases():
    from symswim import (
        dynamics,
        inertia,
        linalg,
        loads,
        noise,
        optimise,
        periodic,
        progress,
        protocol,
        regimes,
        rig,
        shapes,
        tomlio,
        units,
    )
    from symswim import identify as idf
    from symswim.chart import Chart
    from symswim.group import load_group, steer_problem
    from symswim.group_phase import steer_phases
    from symswim.hydro import resistance
    from symswim.invariants import invariants
    from symswim.swimmer import Physical, Swimmer
    from symswim.transition import endpoints

    A = symswim.load_swimmer("A")
    eye, zero = np.eye(3), np.zeros((3, 3))
    return [
        ("unknown swimmer", lambda: symswim.load_swimmer("nonexistent"), "no swimmer file"),
        ("zero magnetisation", lambda: symswim.load_swimmer("A", magnetisation=[0, 0, 0]),
         "magnetisation is zero"),
        ("NaN magnetisation", lambda: symswim.load_swimmer("A", magnetisation=[np.nan, 0, 0]),
         "non-finite"),
        ("NaN mobility", lambda: Swimmer.from_mobility(np.full((3, 3), np.nan), eye, [1, 0, 0]),
         "non-finite"),
        ("wrong shape", lambda: Swimmer.from_mobility(np.zeros((2, 3)), eye, [1, 0, 0]),
         "must be 3x3"),
        ("not positive definite", lambda: Swimmer.from_mobility(zero, -eye, [1, 0, 0]),
         "not positive definite"),
        ("magnetisation of 2", lambda: Swimmer.from_mobility(zero, eye, [1, 0]),
         "3 components"),
        ("singular drag", lambda: Swimmer.from_drag(zero, zero, zero, [1, 0, 0]),
         "not positive definite"),
        ("solve NaN Ma", lambda: symswim.solve(A, Ma=float("nan"), cos_psi=0.0), "must be finite"),
        ("solve Ma < 0", lambda: symswim.solve(A, Ma=-1.0, cos_psi=0.0), "Ma must be >= 0"),
        ("solve |cos psi| > 1", lambda: symswim.solve(A, Ma=0.01, cos_psi=1.5), "[-1, 1]"),
        ("solve a name", lambda: symswim.solve("A", Ma=0.01, cos_psi=0.0),
         "expected a Swimmer or a Chart"),
        ("solve tol < 0", lambda: symswim.solve(A, Ma=0.01, cos_psi=0.0, tol=-1), "tol must be"),
        ("solve_batch shapes",
         lambda: symswim.solve_batch(A, Ma=[0.01, 0.02], cos_psi=[0, 0.1, 0.2]),
         "incompatible shapes"),
        ("Chart of a number", lambda: Chart(3), "expected a Swimmer"),
        ("invariants of a name", lambda: invariants("A"), "expected a Swimmer"),
        ("empty regime grid", lambda: regimes.regime_diagram(A, [], [0.0]), "non-empty"),
        ("NaN regime grid", lambda: regimes.regime_diagram(A, [np.nan, 0.1], [0, 0.1]),
         "must be finite"),
        ("integrate q0 = 0", lambda: dynamics.integrate(A, [0, 0, 0, 0], Ma=0.01, cos_psi=0,
                                                        t_end=1), "non-zero"),
        ("integrate t_end < 0", lambda: dynamics.integrate(A, [0, 0, 0, 1], Ma=0.01, cos_psi=0,
                                                           t_end=-1), "t_end must be"),
        ("integrate q0 of 3", lambda: dynamics.integrate(A, [0, 0, 1], Ma=0.01, cos_psi=0,
                                                         t_end=1), "shape (4,)"),
        ("simulate n_out = 0", lambda: dynamics.simulate(A, [0, 0, 0, 1], Ma=0.01, cos_psi=0,
                                                         t_end=1, n_out=0), "n_out"),
        ("basins n = 0", lambda: dynamics.basins(A, Ma=0.01, cos_psi=0, n=0), "n must be"),
        ("random quaternions n < 0", lambda: dynamics.random_quaternions(-1), "n must be"),
        ("driving margin < 0", lambda: optimise.optimal_driving(A, margin=-1), "margin"),
        ("driving cos psi > 1", lambda: optimise.optimal_driving(A, cos_psi=2.0), "[-1, 1]"),
        ("magnetisation circle", lambda: optimise.optimal_magnetisation(A, n_circle=0),
         "n_circle"),
        ("v_ax curve cos psi > 1", lambda: optimise.vax_curves(Chart(A), [3.0]), "[-1, 1]"),
        ("three beads at 10 deg", lambda: shapes.Beads.three_bead(10), "[60, 180]"),
        ("helix radius < 0", lambda: shapes.Helix(helix_radius=-1, pitch=1, arc_length=7,
                                                  section_radius=0.3), "helix radius"),
        ("hydro panels = 0", lambda: resistance(shapes.Beads.three_bead(90), panels=0),
         "panels must be"),
        ("Langevin xi < 0", lambda: noise.langevin(A, Ma=0.01, cos_psi=0, xi=-1, n=10,
                                                   t_end=1), "xi must be > 0"),
        ("missing protocol", lambda: protocol.read_protocol("/nonexistent.csv"), "cannot read"),
        ("unit of the wrong kind", lambda: units.parse_quantity("5 parsec", "field"),
         "is not a field"),
        ("negative field", lambda: units.parse_quantity("-5 mT", "field"), "must be positive"),
        ("unknown rig", lambda: rig.load_rig("nonexistent"), "no rig file"),
        ("gamma < 0", lambda: loads.Loads(gamma=-1), "gamma must be"),
        ("length < 0", lambda: Physical(length=-1, moment=1e-12), "length must be positive"),
        ("zero vector", lambda: linalg.unit([0, 0, 0]), "must not be zero"),
        ("Hopf points per curve 0", lambda: periodic.hopf_points(A, per_curve=0), "per_curve"),
        ("identify without data", lambda: idf.identify(None), "expected Observations"),
        ("Stokes number density < 0", lambda: inertia.stokes_number(
            density=-1, volume=1, length=1, moment=1, field=1), "density must be"),
        ("transition at no bistable point", lambda: endpoints(A, Ma=0.05, cos_psi=0.01,
                                                              to="faster"), "bistable"),
        ("transition to sideways", lambda: endpoints(A, Ma=0.015, cos_psi=0.01, to="sideways"),
         "'faster' or 'slower'"),
        ("missing group", lambda: load_group("/nonexistent.toml"), "no group file"),
        ("steer: nothing to steer", lambda: steer_problem(load_group("A_pair"), [0.1, -0.1]),
         "nothing to steer"),
        ("steer phases: negative hold", lambda: steer_phases(load_group("A_pair"), [2, -2],
                                                             holds=(None, -0.1)),
         "every hold must be"),
        ("steer phases: refinements < 0", lambda: steer_phases(load_group("A_pair"), [2, -2],
                                                               refinements=-1),
         "refinements must be"),
        ("progress given as a bool", lambda: progress.scaled(True, 3), "not a bool"),
        ("broken TOML", lambda: tomlio.loads("x = ["), "not valid TOML"),
    ]


_API = _api_cases()


@pytest.mark.parametrize("call, fragment", [c[1:] for c in _API], ids=[c[0] for c in _API])
def test_api_bad_input_raises_the_documented_error(call, fragment):
    """Every API row raises :class:`InputError` (a ``ValueError``), one line, never a raw
    numpy/CasADi error or a silent result."""
    with pytest.raises(symswim.InputError) as e:
        call()
    msg = str(e.value)
    assert "\n" not in msg and fragment in msg, msg
