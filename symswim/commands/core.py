"""Core commands: ``swimmers``, ``invariants``, ``equilibria``."""

from __future__ import annotations

from ..equilibria import solve
from ..invariants import invariants
from ..swimmer import load_swimmer, swimmer_names
from ..units import format_quantity as fq
from ._common import (
    add_driving,
    add_json,
    add_swimmer,
    finite_float,
    load,
    print_json,
    resolve_driving,
)
from ._flow import add_flow_option, run_equilibria_in_flow
from ._gravity import add_loads, describe_loads, equilibria_with_loads, loads_keys

__all__ = ["register"]


def register(sub):
    p = sub.add_parser("swimmers", help="list the shipped swimmers",
                       description="List the swimmers shipped with symswim (the paper's "
                                   "appendix data), with their magnetisations and sources. Any "
                                   "command's SWIMMER may be one of these names or a TOML file.")
    add_json(p)
    p.set_defaults(run=_swimmers)

    p = sub.add_parser("invariants", help="SVD invariants of P = M22 [m]x")
    add_swimmer(p)
    add_json(p)
    p.set_defaults(run=_invariants)

    p = sub.add_parser("equilibria", help="every relative equilibrium at (Ma, cos psi)")
    add_swimmer(p)
    add_driving(p)
    add_loads(p)
    add_flow_option(p)
    p.add_argument("--cos-psi", type=finite_float, required=True, dest="cos_psi",
                   help="cosine of the cone angle psi, in [-1, 1]")
    add_json(p)
    p.set_defaults(run=_equilibria)


def _swimmers(args):
    rows = []
    for name in swimmer_names():
        sw = load_swimmer(name)
        rows.append({"name": name, "magnetisation": sw.magnetisation.tolist(),
                     "magnetisations": sorted(sw.magnetisations),
                     "source": " ".join(sw.source.split())})
    if args.json:
        print_json({"swimmers": rows})
        return
    for r in rows:
        alts = r["magnetisations"]
        alts = f"  (magnetisations: {', '.join(alts)})" if alts else ""
        print(f"{r['name']:<20} {r['source'][:70]}...{alts}")


def _invariants(args):
    sw = load(args)
    inv = invariants(sw)
    if args.json:
        d = inv.as_dict()
        d.update(swimmer=sw.name, magnetisation=sw.magnetisation.tolist())
        print_json(d)
        return
    print(f"swimmer {sw.name}, m = [{', '.join(f'{x:.4f}' for x in sw.magnetisation)}]")
    for key in ("sigma1", "sigma2", "c01", "c02", "c11", "c12", "theta0", "rho"):
        print(f"  {key:<7} = {getattr(inv, key): .6g}")
    print("  (beta2 = beta0 x beta1 right-handed; sign of beta1 such that c01 > 0)")
    if inv.degenerate:
        print("  note: sigma1 = sigma2 (degenerate P): beta1, beta2 are not unique and the "
              "equilibria may form continua")


def _equilibria(args):
    sw = load(args)
    driving = resolve_driving(args, sw)
    if run_equilibria_in_flow(args, sw, driving):
        return
    res = equilibria_with_loads(args, sw, "equilibria")
    if res is None:  # no load options (never a fallback: an empty LoadedSet is a result)
        res = solve(sw, Ma=driving.Ma, cos_psi=args.cos_psi)
    sc = driving.scaling(sw)
    if args.json:
        if sc is None:
            print_json(res.as_dict() | loads_keys(args, sw))
        else:
            from ..lab import si_equilibria  # deferred: CLI start-up (commands/__init__)

            print_json(si_equilibria(res, sc) | loads_keys(args, sw))
        return
    what = ("a continuum of equilibria" if res.continuum
            else f"{res.count} equilibria, {res.stable_count} stable")
    print(f"swimmer {sw.name}: Ma = {res.Ma:g}, cos psi = {res.cos_psi:g}: {what}")
    if sc is not None:
        _print_physical(res, sc)
    if res.message:
        print(f"  note: {res.message}")
    if hasattr(res, "loads"):
        print("  " + describe_loads(res.loads) + " (v_ax includes sedimentation)")
        _print_loaded(res)
        return
    if res.count:
        print(f"  {'#':>2} {'theta':>9} {'phi':>8} {'index':>5} {'stable':>6} {'v_ax':>12} "
              f"{'pitch':>10} {'radius':>9} {'twin':>4}  max Re(eig)")
    for k, e in enumerate(res):
        print(f"  {k:>2} {e.theta:9.5f} {e.phi:8.5f} {e.index:5d} {str(e.stable):>6} "
              f"{e.v_ax:12.4e} {e.pitch:10.4e} {e.radius:9.4e} {e.twin:4d}  "
              f"{e.eigenvalues.real.max(): .3e}")


def _print_loaded(res):
    """The table of a :class:`~symswim.loads.LoadedSet` (its equilibria have no chart angles
    or twins: the body-frame rotation axis ``e3`` instead)."""
    if res.count:
        print(f"  {'#':>2} {'e3 (body frame)':>26} {'index':>5} {'stable':>6} {'v_ax':>12} "
              f"{'v_up':>12} {'pitch':>10} {'radius':>9}  max Re(eig)")
    for k, e in enumerate(res):
        e3 = " ".join(f"{x:8.5f}" for x in e.e3)
        print(f"  {k:>2} {e3:>26} {e.index:5d} {str(e.stable):>6} {e.v_ax:12.4e} "
              f"{e.v_up:12.4e} {e.pitch:10.4e} {e.radius:9.4e}  "
              f"{e.eigenvalues.real.max(): .3e}")


def _print_physical(res, sc):
    from ..lab import si_equilibria  # deferred: CLI start-up (commands/__init__)

    d = si_equilibria(res, sc)
    print(f"  field {fq(d['field_T'], 'field')} at {fq(d['frequency_Hz'], 'frequency')}; "
          f"t_c = {fq(d['t_c_s'], 'time')}; step-out at "
          f"{fq(d['stepout_frequency_Hz'], 'frequency')} (Ma {d['stepout_Ma']:.5g})")
    for k, e in enumerate(d["equilibria"]):
        if e["stable"]:
            print(f"  stable #{k}: {fq(e['speed_m_per_s'], 'speed')}, pitch "
                  f"{fq(e['pitch_m'], 'length')}, radius {fq(e['radius_m'], 'length')}")
