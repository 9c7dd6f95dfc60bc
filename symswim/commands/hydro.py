"""``symswim hydro helix|beads|mesh|spheroid``: drag matrices from a shape, written as a swimmer
file; with ``--wall-height`` (and ``--tilt``) the drag and mobility above a no-slip wall (issue
30); with ``--strain`` also the strain couplings, the file's ``[strain]`` table (issue 29)."""

from __future__ import annotations

from ..errors import InputError, SolverError
from ..files import read_text
from ..linalg import unit
from ..progress import Progress
from ..swimmer import WATER_VISCOSITY_20C, Physical, Swimmer
from ._common import add_json, finite_float, parse_vector, positive_int, print_json, quantity

__all__ = ["register"]

JSON_KEYS = ("D11", "D12", "D22", "error_estimate", "centroid")
#: Further keys of ``--json`` with ``--wall-height``: the pose and the mobility blocks (wall axes)
WALL_JSON_KEYS = ("wall_height", "tilt", "M11", "M12", "M22")
#: Further key of ``--json`` with ``--strain`` (:meth:`symswim.hydro.StrainCouplings.as_dict`)
STRAIN_JSON_KEYS = ("strain",)


def register(sub):
    p = sub.add_parser("hydro", help="Stokes drag matrix of a shape (helix, beads, mesh) -> "
                                     "swimmer file")
    kinds = p.add_subparsers(dest="shape_kind", metavar="SHAPE")

    h = kinds.add_parser("helix", help="capped helical rod of the paper's appendix A")
    h.add_argument("--helix-radius", type=finite_float, required=True, dest="helix_radius",
                   help="radius of the helical centreline (units of l)")
    h.add_argument("--pitch", type=finite_float, required=True,
                   help="pitch of the helical centreline, advance per turn (units of l)")
    h.add_argument("--arc-length", type=finite_float, required=True, dest="arc_length",
                   help="arc length of the centreline (caps excluded)")
    h.add_argument("--section-radius", type=finite_float, required=True, dest="section_radius",
                   help="radius of the circular cross-section of the rod (units of l)")
    _common(h)

    b = kinds.add_parser("beads", help="rigid cluster of spheres (touching allowed)")
    b.add_argument("--centres", help="bead centres 'x,y,z;x,y,z;...'")
    b.add_argument("--radii", help="bead radii 'r1,r2,...' (one value: all equal)")
    b.add_argument("--file", help="text file with one bead per line: x y z r")
    b.add_argument("--three-bead", type=finite_float, metavar="ANGLE", dest="three_bead",
                   help="three touching beads with this vertex angle [deg] (radius from "
                        "--radii, default 1)")
    _common(b)

    m = kinds.add_parser("mesh", help="closed triangulated surface (STL ascii/binary, OBJ)")
    m.add_argument("path", metavar="FILE", help="FILE.stl or FILE.obj")
    m.add_argument("--scale", type=finite_float, default=1.0,
                   help="multiply the mesh coordinates by this factor (default 1)")
    _common(m)

    s = kinds.add_parser("spheroid", help="spheroid with semi-axis R along body z, 1 across")
    s.add_argument("--aspect", type=finite_float, required=True, metavar="R",
                   help="the semi-axis along z (R > 1 prolate, R < 1 oblate)")
    _common(s)
    p.set_defaults(run=_run)


def _common(p):
    p.add_argument("--magnetisation", metavar="X,Y,Z",
                   help="body-frame magnetisation direction of the swimmer file (default "
                        "1,0,0)")
    p.add_argument("--out", metavar="FILE.toml", help="write a swimmer file")
    p.add_argument("--name", help="swimmer name in the file (default: the file's stem)")
    p.add_argument("--tolerance", type=finite_float, default=0.01,
                   help="target estimated relative error (default 0.01); panels are doubled "
                        "until it is met")
    p.add_argument("--panels", type=positive_int, default=1200,
                   help="panels of the finer of the two solves to start with (default 1200)")
    p.add_argument("--max-panels", type=positive_int, default=4000, dest="max_panels",
                   help="largest number of panels tried (default 4000; memory ~ 72 N^2 bytes)")
    p.add_argument("--reference-point", metavar="X,Y,Z", dest="reference_point",
                   help="reference point of the torques (default: the volume centroid)")
    p.add_argument("--wall-height", type=finite_float, default=None, metavar="H",
                   dest="wall_height",
                   help="a no-slip wall a distance H below the reference point: the blocks "
                        "are then in the wall's axes (z normal to the wall, wall at z = 0)")
    p.add_argument("--tilt", type=finite_float, default=None, metavar="DEG",
                   help="with --wall-height: the body turned by DEG degrees about the wall's y "
                        "axis (its x axis towards the wall; default 0)")
    p.add_argument("--strain", action="store_true",
                   help="also the strain couplings (the response to a linear flow's strain), "
                        "written as the swimmer file's [strain] table (unbounded fluid only)")
    _physical_options(p)
    add_json(p)


def _physical_options(p):
    """The [physical] table of the swimmer file (issue 15)."""
    p.add_argument("--length", type=quantity("length"), default=None, metavar="L",
                   help="physical size of the geometry's length unit (e.g. 2um): writes the "
                        "[physical] table (needs --moment; volume from the geometry)")
    p.add_argument("--moment", type=quantity("moment"), default=None, metavar="M",
                   help="magnetic moment |m| (e.g. 1e-12A*m^2) for the [physical] table")
    p.add_argument("--viscosity", type=quantity("viscosity"), default=None, metavar="ETA",
                   help="fluid viscosity (default water at 20 C, 1.0016 mPa*s)")
    p.add_argument("--density", type=quantity("density"), default=None, metavar="RHO",
                   help="density of the swimmer (optional, e.g. 8900kg/m^3)")


def physical_from_args(args, res):
    """The :class:`~symswim.swimmer.Physical` of ``--length`` etc. and a resistance result
    (volume ``V l^3``; centre of volume relative to the reference point, units l), or None."""
    if args.length is None:
        if any(getattr(args, k) is not None for k in ("moment", "viscosity", "density")):
            raise InputError("--moment/--viscosity/--density go with --length")
        return None
    if args.moment is None:
        raise InputError("--length needs --moment (the [physical] table needs both)")
    eta = WATER_VISCOSITY_20C if args.viscosity is None else args.viscosity
    cov = (res.centroid - res.reference_point).tolist()
    return Physical(length=args.length, moment=args.moment, viscosity=eta,
                    density=args.density, volume=float(res.volume) * args.length**3,
                    centre_of_volume=tuple(cov))


def check_physical_args(args, shape) -> None:
    """Check the ``[physical]`` data of ``--length`` etc. before the BEM solve (the volume
    from the shape's own, when it has one, else ``l^3``), so that a bad value (``--length=
    1e300m``: ``V l^3`` overflows) is refused up front rather than after the solve, losing
    it."""
    if args.length is None:
        return
    eta = WATER_VISCOSITY_20C if args.viscosity is None else args.viscosity
    Physical(length=args.length, moment=args.moment, viscosity=eta, density=args.density)
    try:
        volume = float(getattr(shape, "volume", 1.0)) * args.length**3
    except (TypeError, ValueError):  # a shape whose volume is only known after meshing
        volume = args.length**3
    except OverflowError:
        volume = float("inf")
    Physical(length=args.length, moment=args.moment, viscosity=eta, density=args.density,
             volume=volume)


def _shape(args):

    from ..shapes import Beads, Helix, read_mesh  # deferred: CLI start-up (commands/__init__)

    if args.shape_kind == "helix":
        return Helix(args.helix_radius, args.pitch, args.arc_length, args.section_radius)
    if args.shape_kind == "spheroid":
        from ..fluid.jeffery import AxialSpheroid  # deferred: CLI start-up (commands/__init__)

        return AxialSpheroid(args.aspect)
    if args.shape_kind == "beads":
        if args.three_bead is not None:
            r = parse_vector(args.radii, 1, "--radii")[0] if args.radii else 1.0
            return Beads.three_bead(args.three_bead, r)
        if args.file:
            try:
                text = read_text(args.file, "beads file")
                rows = [ln.split() for ln in text.splitlines()
                        if ln.strip() and not ln.lstrip().startswith("#")]
                vals = [[float(x) for x in r] for r in rows]
            except OSError as exc:
                raise InputError(f"cannot read {args.file!r}: {exc.strerror}") from None
            except ValueError:
                raise InputError(f"{args.file}: each line must be 'x y z r'") from None
            if not vals or any(len(v) != 4 for v in vals):
                raise InputError(f"{args.file}: each line must be 'x y z r'")
            return Beads([v[:3] for v in vals], [v[3] for v in vals])
        if not args.centres or not args.radii:
            raise InputError("give --centres and --radii, --file, or --three-bead")
        centres = [parse_vector(c, 3, "each bead centre") for c in args.centres.split(";")]
        radii = parse_vector(args.radii, len(args.radii.split(",")), "--radii")
        return Beads(centres, radii)
    mesh = read_mesh(args.path)
    if args.scale != 1.0:
        if not args.scale > 0:
            raise InputError("--scale must be positive")
        from ..shapes import TriangleMesh  # deferred: CLI start-up (commands/__init__)

        mesh = TriangleMesh(mesh.vertices * args.scale, mesh.faces, name=mesh.name)
    return mesh


def _run(args):
    from pathlib import Path

    from ..hydro import resistance_to_tolerance  # deferred: CLI start-up (commands/__init__)

    if args.shape_kind is None:
        raise InputError("hydro needs a shape: helix, beads, mesh or spheroid")
    shape = _shape(args)
    m = unit(parse_vector(args.magnetisation, 3, "--magnetisation"), "--magnetisation") \
        if args.magnetisation else [1.0, 0.0, 0.0]
    if args.name is not None and not args.name.strip():
        raise InputError("--name must not be empty")
    ref = parse_vector(args.reference_point, 3, "--reference-point") \
        if args.reference_point else None
    if args.max_panels < args.panels:
        raise InputError("--max-panels must be at least --panels")
    if args.length is not None and args.moment is None:
        raise InputError("--length needs --moment (the [physical] table needs both)")
    if args.length is None and any(getattr(args, k) is not None
                                   for k in ("moment", "viscosity", "density")):
        raise InputError("--moment/--viscosity/--density go with --length")
    check_physical_args(args, shape)
    wall = _wall(args)
    with Progress(1.0, "hydro") as bar:
        res = resistance_to_tolerance(shape, tolerance=args.tolerance, panels=args.panels,
                                      max_panels=args.max_panels, reference_point=ref,
                                      progress=bar, wall=wall, strain=args.strain)
    if not res.success:
        raise SolverError(res.message)
    physical = physical_from_args(args, res)
    if args.out:
        sw = to_swimmer(res, shape, m, name=args.name or Path(args.out).stem)
        if physical is not None:
            sw = sw.with_physical(physical)
        sw.save(args.out)
    if args.json:
        d = {k: v for k, v in res.as_dict().items()}
        d["file"] = args.out
        if wall is not None:
            d.update(_wall_json(res, wall))
        if physical is not None:
            d["physical"] = physical.to_dict()
        print_json(d)
        return
    _print_human(res, args.out)


def _wall(args):
    """The :class:`~symswim.fluid.Wall` of ``--wall-height``/``--tilt``, or None."""
    if args.wall_height is None:
        if args.tilt is not None:
            raise InputError("--tilt goes with --wall-height")
        return None
    from ..fluid import Wall  # deferred: CLI start-up (commands/__init__)

    return Wall(args.wall_height, 0.0 if args.tilt is None else args.tilt)


def _wall_json(res, wall):
    """The pose and the mobility blocks (wall axes) for ``--json``."""
    M11, M12, M22 = res.mobility()
    return {"wall_height": wall.height, "tilt": wall.tilt, "M11": M11.tolist(),
            "M12": M12.tolist(), "M22": M22.tolist()}


def to_swimmer(res, shape, magnetisation, *, name):
    """The :class:`~symswim.swimmer.Swimmer` of a resistance result (metadata: geometry and
    the solver's error estimate)."""
    geometry = dict(shape.geometry())
    if geometry.get("kind") == "beads":  # flat lists only (one level of tables)
        geometry["centres"] = [x for c in geometry["centres"] for x in c]
    from ..fluid.linear import strain_table  # deferred: CLI start-up (commands/__init__)

    hydro = {"method": res.stats["method"], "error_estimate": res.error_estimate,
             "error_D11": res.block_errors["D11"], "error_D12": res.block_errors["D12"],
             "error_D22": res.block_errors["D22"],
             "reference_point": res.reference_point.tolist(),
             "centroid": res.centroid.tolist(), "volume": res.volume,
             "panels": [lv["n_panels"] for lv in res.levels]}
    near = ""
    if "wall" in res.stats:  # the blocks are those of one pose, in the wall's axes
        hydro["wall"] = dict(res.stats["wall"])
        near = (f" above a no-slip wall (height {res.stats['wall']['height']:g}, tilt "
                f"{res.stats['wall']['tilt']:g} deg; wall axes)")
    source = (f"symswim hydro {geometry['kind']}: Stokes drag (eta = 1, input length unit) about "
              f"the {_where(res)}{near}"
              f", estimated relative error {res.error_estimate:.1e}")
    metadata = {"geometry": geometry, "hydro": hydro}
    if res.strain is not None:
        metadata["strain"] = strain_table(res.strain)
    return Swimmer.from_drag(res.D11, res.D12, res.D22, magnetisation, name=name,
                             source=source, symmetrise=True, metadata=metadata)


def _print_human(res, out):
    import numpy as np

    with np.printoptions(precision=5, suppress=True, linewidth=100):
        if "wall" in res.stats:
            w = res.stats["wall"]
            print(f"above a no-slip wall: reference point at height {w['height']:g}, tilt "
                  f"{w['tilt']:g} deg; blocks in the wall's axes (z normal to the wall)")
        print(f"drag matrix about {np.array2string(res.reference_point, precision=5)} "
              f"(volume centroid {np.array2string(res.centroid, precision=5)})")
        for name in ("D11", "D12", "D22"):
            print(f"{name} =\n{getattr(res, name)}")
        if "wall" in res.stats:
            for name, block in zip(("M11", "M12", "M22"), res.mobility()):
                print(f"{name} =\n{block}")
        if res.strain is not None:
            print(f"strain couplings (V - U = G : E, omega - Omega = H : E) per unit strain "
                  f"xy, xz, yz, xx-yy, xx+yy-2zz:\n{res.strain.matrix}\nestimated error "
                  f"{res.strain.error_estimate:.1e}")
    errs = res.block_errors
    print(f"estimated relative error {res.error_estimate:.2e} (D11 {errs['D11']:.1e}, "
          f"D12 {errs['D12']:.1e}, D22 {errs['D22']:.1e}); panels "
          f"{[lv['n_panels'] for lv in res.levels]}, {res.stats['seconds']:.1f} s")
    if out:
        print(f"wrote {out}")


def _where(res):
    import numpy as np

    if np.allclose(res.reference_point, res.centroid, rtol=0, atol=1e-12):
        return "volume centroid"
    return f"point {res.reference_point.tolist()}"
