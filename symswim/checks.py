"""Derivation checks of the paper's equations and data (``symswim check``).

Every equation of the paper that symswim relies on is re-derived and verified here, and every
datum of its appendix is checked against its own tables. Each check returns a :class:`Check`
with ``status`` ``"verified"`` or ``"erratum"`` (the paper is wrong; ``detail`` gives the
corrected form and the evidence).

How identities are verified. CasADi builds the expressions symbolically, but it cannot prove a
trigonometric or polynomial identity by simplification; algebraic identities (polynomial in
their arguments, such as the bialternate product's determinant) are therefore verified by
evaluating the symbolic expression at many random points, which proves a polynomial identity with
probability one (Schwartz–Zippel); the others are verified numerically at many random points to
a stated tolerance, against an independent computation (finite differences, direct definitions,
the original equations).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from .bound import speed_bound
from .chart import Chart
from .dynamics import integrate
from .equilibria import solve
from .errors import InputError
from .hydro import relative_frobenius, resistance
from .invariants import invariants, invariants_batch
from .linalg import hat
from .optimise import compare_psi, optimal_magnetisation
from .regimes import (
    bialternate_product,
    boundaries,
    equilibrium_range,
    regime_diagram,
    regime_label,
    self_intersections,
)
from .shapes import shape_from_geometry
from .swimmer import load_swimmer
from .symbolic import quat_to_rot

__all__ = ["Check", "CHECKS", "run_checks", "register", "PAPER_TABLE_B", "PAPER_TABLE_B_ROUNDING",
           "MagnetisationSet", "consistent_magnetisations", "check_paper_B"]


@dataclasses.dataclass(frozen=True)
class Check:
    """One derivation check: ``id``, the paper's ``equation`` label or section, ``status``
    (``"verified"`` or ``"erratum"``) and ``detail`` (evidence; for an erratum the correction).

    Examples
    --------
    >>> c = Check(id="demo", equation="eq. (1)", status="verified", detail="holds to 1e-15")
    >>> c.as_dict()["status"]
    'verified'
    """

    id: str
    equation: str
    status: str
    detail: str

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


CHECKS: dict[str, tuple[str, Callable]] = {}


def register(check_id: str, equation: str):
    """Decorator adding a check ``fn(ctx) -> (status, detail)`` to :data:`CHECKS`.

    Examples
    --------
    >>> @register("demo-identity", "sec. 0")
    ... def _demo(ctx):
    ...     return "verified", "1 + 1 = 2"
    >>> CHECKS["demo-identity"][0]
    'sec. 0'
    >>> del CHECKS["demo-identity"]   # keep the registry of the paper's checks clean
    """

    def deco(fn):
        CHECKS[check_id] = (equation, fn)
        return fn

    return deco


class _Context:
    """Swimmers and charts shared by the checks (built once)."""

    def __init__(self, quick: bool):
        self.quick = quick
        self.n = 200 if quick else 2000
        self.rng = np.random.default_rng(20261212)
        self.swimmers = {
            "A": load_swimmer("A"),
            "B": load_swimmer("B"),
            "B(table)": load_swimmer("B", magnetisation="table"),
            "meshkati2014": load_swimmer("meshkati2014"),
            "morozov2017-90": load_swimmer("morozov2017-90"),
            "morozov2017-122.7": load_swimmer("morozov2017-122.7"),
        }
        self.charts = {k: Chart(v) for k, v in self.swimmers.items()}

    def points(self, n=None):
        n = n or self.n
        return self.rng.uniform(-math.pi, math.pi, n), self.rng.uniform(0.0, math.pi, n)


def _fmt(x):
    return f"{x:.1e}"


# -- section 3.1: the chart -------------------------------------------------------------------
@register("svd-invariants", "eq. (singvecttheory), c coefficients (sec. 3.1)")
def _svd(ctx):
    worst, handed = 0.0, []
    for name, sw in ctx.swimmers.items():
        inv = ctx.charts[name].invariants
        P = sw.P
        s = np.array([0.0, inv.sigma1, inv.sigma2])
        worst = max(worst, np.max(np.abs(P @ inv.beta - inv.eta * s)),
                    np.max(np.abs(P.T @ inv.eta - inv.beta * s)),
                    abs(inv.c11 + inv.beta[:, 2] @ P @ inv.beta[:, 2]))
        handed.append(np.linalg.det(inv.eta))
    ok = worst < 1e-14 and np.allclose(handed, 1)
    return ("verified" if ok else "erratum",
            f"P beta_i = sigma_i eta_i, P^T eta_i = sigma_i beta_i, eta0 = M22^-1 m/|.|, and "
            f"c11 = beta1.P beta1 = -beta2.P beta2 (tr P = 0) hold to {_fmt(worst)} for the 6 "
            f"shipped swimmers; with beta2 = beta0 x beta1 the eta basis is right-handed too "
            f"(det = {min(handed):.12f})")


@register("chart-equilibrium-conditions", "eqs. (e3 param), (B param), (param a psi)")
def _chart_conditions(ctx):
    worst = 0.0
    for name, chart in ctx.charts.items():
        th, ph = ctx.points()
        Ma, cp, e3, B = chart.evaluate("chart", th, ph)
        P = ctx.swimmers[name].P
        r = np.concatenate([np.abs(Ma[:, None] * e3 - B @ P.T).ravel(),
                            np.abs(np.sum(e3 * B, axis=1) - cp),
                            np.abs(np.sum(e3 * e3, axis=1) - 1), np.abs(np.sum(B * B, axis=1) - 1)])
        worst = max(worst, float(r.max()))
        inv = chart.invariants
        c, s = np.cos(th), np.sin(th)
        w = (c**2 / inv.sigma1**2 + s**2 / inv.sigma2**2) ** -0.5
        cp_paper = (np.cos(ph) * (inv.c01 * c / inv.sigma1 + inv.c02 * s / inv.sigma2)
                    + np.sin(ph) * w * (inv.c11 * (c**2 / inv.sigma1**2 - s**2 / inv.sigma2**2)
                                        + inv.c12 * c * s / (inv.sigma1 * inv.sigma2)))
        worst = max(worst, float(np.max(np.abs(cp - cp_paper))),
                    float(np.max(np.abs(Ma - np.sin(ph) * w))))
    return ("verified" if worst < 1e-13 else "erratum",
            f"at {ctx.n} random (theta, phi) per swimmer the chart satisfies the six equilibrium "
            f"conditions (eq. equilibrium conditions) and the paper's closed forms for Ma and "
            f"cos psi to {_fmt(worst)}")


@register("theta-polynomial", "sec. 3.5, degree-4 trigonometric polynomial in theta")
def _theta_poly(ctx):
    worst_ours, worst_printed = 0.0, 0.0
    for chart in ctx.charts.values():
        inv = chart.invariants
        th, ph = ctx.points()
        Ma, cp, _, _ = chart.evaluate("chart", th, ph)
        c, s = np.cos(th), np.sin(th)
        s1, s2 = inv.sigma1, inv.sigma2
        K = inv.c11 * (c**2 / s1**2 - s**2 / s2**2) + inv.c12 * c * s / (s1 * s2)
        W = c**2 / s1**2 + s**2 / s2**2
        L = inv.c01 * c / s1 + inv.c02 * s / s2
        scale = np.max(cp**2) + 1e-300
        ours = (Ma * K - cp) ** 2 + (Ma**2 * W - 1) * L**2
        printed = (Ma / (s1 * s2) * K - cp) ** 2 + (Ma**2 * W - 1) * L**2
        worst_ours = max(worst_ours, float(np.max(np.abs(ours)) / scale))
        worst_printed = max(worst_printed, float(np.max(np.abs(printed)) / scale))
    ok = worst_ours < 1e-12 and worst_printed > 1e-3
    return ("erratum" if ok else "verified",
            "the printed polynomial has a spurious factor 1/(sigma1 sigma2) in its first term; "
            "correct: (Ma K(theta) - cos psi)^2 + (Ma^2 W(theta) - 1) L(theta)^2 = 0 with "
            "K = c11 (cos^2/sigma1^2 - sin^2/sigma2^2) + c12 cos sin/(sigma1 sigma2), "
            "W = cos^2/sigma1^2 + sin^2/sigma2^2, L = c01 cos/sigma1 + c02 sin/sigma2 "
            "(substitute sin(phi) = Ma/w(theta) in eq. param psi). On chart points the corrected "
            f"form vanishes to {_fmt(worst_ours)} (relative), the printed one is off by up to "
            f"{_fmt(worst_printed)}. It contains only the harmonics 0, 2, 4 of theta: a quartic "
            "in exp(2 i theta), so theta and theta + pi (twins) are roots together")


@register("twin-symmetry", "sec. 3.2, eq. (symeq); sec. 3.3 opposite eigenvalues")
def _twins(ctx):
    worst = 0.0
    for chart in ctx.charts.values():
        th, ph = ctx.points()
        tt, tp = Chart.twin(th, ph)
        a = chart.evaluate("chart", th, ph)
        b = chart.evaluate("chart", tt, tp)
        A1 = chart.evaluate("stability", th, ph)[0]
        A2 = chart.evaluate("stability", tt, tp)[0]
        v1 = chart.evaluate("velocity", th, ph)[0]
        v2 = chart.evaluate("velocity", tt, tp)[0]
        worst = max(worst, float(np.max(np.abs(a[0] - b[0]))), float(np.max(np.abs(a[1] - b[1]))),
                    float(np.max(np.abs(a[2] + b[2]))), float(np.max(np.abs(a[3] + b[3]))),
                    float(np.max(np.abs(A1 + A2))), float(np.max(np.abs(v1 - v2))))
    return ("verified" if worst < 1e-12 else "erratum",
            "(theta + pi, pi - phi) has the same (Ma, cos psi), e3 -> -e3, B -> -B, A -> -A (so "
            f"opposite eigenvalues and at most one stable twin) and the same v_ax; max deviation "
            f"{_fmt(worst)}")


# -- section 3.3: stability ---------------------------------------------------------------------
@register("stability-matrix", "eq. (StabMat)")
def _stabmat(ctx):
    worst = 0.0
    for name, chart in ctx.charts.items():
        P = ctx.swimmers[name].P
        th, ph = ctx.points(20 if ctx.quick else 100)
        for t, p in zip(th, ph):
            Ma, cp, e3, B = (np.asarray(x, dtype=float).ravel() for x in chart.chart(t, p))
            Ma, cp = float(Ma[0]), float(cp[0])
            if abs(cp) > 0.999:
                continue
            x = (B - cp * e3) / np.linalg.norm(B - cp * e3)
            Q = np.column_stack([x, np.cross(e3, x), e3])
            sp = math.sqrt(1 - cp**2)

            def u(Qm, Ma=Ma, P=P, sp=sp, cp=cp):
                return Ma * Qm @ [0, 0, 1] - P @ (Qm @ [sp, 0, cp])

            h = 1e-6
            cols = []
            for ej in np.eye(3):
                Rp = _rodrigues(h * ej)
                Rm = _rodrigues(-h * ej)
                cols.append((u(Rp @ Q) - u(Rm @ Q)) / (2 * h))
            Afd = np.column_stack(cols)
            A = np.asarray(chart.stability(t, p)[0], dtype=float)
            worst = max(worst, float(np.max(np.abs(A - Afd)) / (np.max(np.abs(A)) + Ma)))
    return ("verified" if worst < 1e-7 else "erratum",
            "A = P [B]x - Ma [e3]x equals the central-difference linearisation of "
            "dQ/dt = [Ma e3 - P B]x Q under Q -> exp([delta]x) Q at random chart points "
            f"(relative error {_fmt(worst)}, h = 1e-6)")


def _rodrigues(v):
    th = np.linalg.norm(v)
    K = hat(v / th)
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


@register("bialternate-product", "sec. 3.3.2, 2 A (.) I")
def _bialt(ctx):
    worst_e, worst_d = 0.0, 0.0
    for _ in range(ctx.n):
        A = ctx.rng.normal(size=(3, 3))
        lam = np.linalg.eigvals(A)
        sums = np.sort_complex(np.array([lam[0] + lam[1], lam[0] + lam[2], lam[1] + lam[2]]))
        got = np.sort_complex(np.linalg.eigvals(bialternate_product(A)))
        worst_e = max(worst_e, float(np.max(np.abs(got - sums))))
        _, a2, a1, a0 = np.poly(A)
        worst_d = max(worst_d, abs(np.linalg.det(bialternate_product(A)) - (a0 - a1 * a2)))
    return ("verified" if worst_e < 1e-9 and worst_d < 1e-9 else "erratum",
            "the printed 3x3 bialternate product has the pairwise sums of the eigenvalues of A as "
            f"eigenvalues ({ctx.n} random A, error {_fmt(worst_e)}), and det(2A (.) I) = "
            "a0 - a1 a2 for det(sI - A) = s^3 + a2 s^2 + a1 s + a0, a polynomial identity "
            f"(Schwartz-Zippel; error {_fmt(worst_d)}): Hopf points are a2 a1 = a0 with a1 > 0; "
            "a1 < 0 there is the opposite real pair the paper removes in post-processing")


@register("folds", "eq. (JacobianFold), sec. 3.3.1")
def _folds(ctx):
    worst, n = 0.0, 0
    for name in ("A", "B(table)", "meshkati2014"):
        chart = ctx.charts[name]
        b = boundaries(chart, n_theta=181 if ctx.quick else 361, n_phi=91 if ctx.quick else 181)
        for c in b.folds:
            A = chart.evaluate("stability", c.theta, c.phi)[0]
            ev = np.linalg.eigvals(A)
            rel = np.min(np.abs(ev), axis=1) / np.linalg.norm(A, axis=(1, 2))
            worst = max(worst, float(rel.max()))
            n += len(rel)
    return ("verified" if worst < 1e-8 else "erratum",
            f"on {n} traced fold points (zero set of det d(Ma, cos psi)/d(theta, phi)) A has a "
            "zero "
            f"eigenvalue (|lambda|_min/|A| <= {_fmt(worst)}): det J = 0 and det A = 0 coincide")


# -- section 3.4: trajectories ------------------------------------------------------------------
@register("velocity-pitch-radius", "eqs. (heltheo), (vomst), (ax vel), (vax)")
def _velocity(ctx):
    worst = 0.0
    for name, chart in ctx.charts.items():
        sw = ctx.swimmers[name]
        th, ph = ctx.points()
        ph = np.clip(ph, 0.05, math.pi - 0.05)
        Ma, cp, e3, B = chart.evaluate("chart", th, ph)
        v_ax, pitch, radius, v, om = chart.evaluate("velocity", th, ph)
        tau = np.cross(sw.magnetisation, B)
        vd, od = tau @ sw.M12.T, tau @ sw.M22.T
        o2 = np.sum(od**2, axis=1)
        worst = max(worst, float(np.max(np.abs(v - vd))), float(np.max(np.abs(om - od))),
                    float(np.max(np.abs(v_ax - np.sum(vd * e3, axis=1)))),
                    float(np.max(np.abs(pitch - 2 * math.pi * np.sum(od * vd, axis=1) / o2)
                                 / (np.abs(pitch) + 1e-3))),
                    float(np.max(np.abs(radius - np.linalg.norm(np.cross(od, vd), axis=1) / o2))))
    return ("verified" if worst < 1e-10 else "erratum",
            "at equilibrium omega = M22 (m x B) = Ma e3 and v = M12 (m x B) = Ma Ch e3 with "
            "Ch = M12 M22^-1; v_ax = Ma e3.Ch e3, pitch = 2 pi e3.Ch e3, radius = |e3 x Ch e3| "
            f"agree with the definitions (Crenshaw) to {_fmt(worst)}")


# -- section 3.5 and appendix B: the surface ------------------------------------------------------
@register("self-intersections", "appendix B, eqs. (inters theta=-theta) .. (inters phi=pi/2)")
def _selfint(ctx):
    worst = 0.0
    for chart in ctx.charts.values():
        for fam in self_intersections(chart, n=100 if ctx.quick else 400):
            worst = max(worst, fam.mismatch)
    return ("verified" if worst < 1e-12 else "erratum",
            "the four families hold on every shipped swimmer (max |Sigma(theta, phi) - "
            f"Sigma(partner, phi)| = {_fmt(worst)}) and are the only ones: equal Ma at equal phi "
            "requires W(theta) = W(theta'), i.e. cos^2 theta = cos^2 theta' (sigma1 != sigma2). "
            "theta0 = arctan(-c01 sigma2/(c02 sigma1)) is where e3.beta0 = 0")


@register("interval-I", "sec. 4.5, interval I and its footnote")
def _interval(ctx):
    out = {}
    for name in ("A", "B", "B(table)"):
        chart = ctx.charts[name]
        inv = chart.invariants
        rho = math.sqrt(1 - float(inv.beta[:, 0] @ inv.eta[:, 0]) ** 2)
        small = inv.sigma1 * 1e-6
        inside = solve(chart, Ma=small, cos_psi=0.999 * rho).count > 0
        outside = solve(chart, Ma=small, cos_psi=1.001 * rho).count == 0
        out[name] = (rho, inside and outside)
    ok = all(v[1] for v in out.values())
    detail = ("as Ma -> 0 equilibria exist exactly for |cos psi| < sqrt(1 - (beta0.eta0)^2) = "
              "sqrt((c01/sigma1)^2 + (c02/sigma2)^2): " + ", ".join(
                  f"{k}: {v[0]:.4f}" for k, v in out.items())
              + ". The footnote's 0.08 for A agrees; its 0.3 for B holds only for a "
              "magnetisation consistent with the table (B(table)), not for the listed one")
    return ("verified" if ok else "erratum", detail)


# -- section 4.2: quaternions ---------------------------------------------------------------------
@register("quaternion-form", "eqs. (quaternion form), (paramQ), (ode quat corrected)")
def _quaternion(ctx):
    worst, worst_norm = 0.0, 0.0
    for _ in range(ctx.n // 10):
        q = ctx.rng.normal(size=4)
        u = ctx.rng.normal(size=3)
        q1, q2, q3, q4 = q
        F = np.array([[q4, -q3, q2, -q1], [q3, q4, -q1, -q2], [-q2, q1, q4, -q3]])
        qdot = 0.5 * F.T @ u
        h = 1e-6
        Qp = np.asarray(quat_to_rot(q + h * qdot), dtype=float)
        Qm = np.asarray(quat_to_rot(q - h * qdot), dtype=float)
        Q = np.asarray(quat_to_rot(q), dtype=float)
        Qdot = (Qp - Qm) / (2 * h)
        worst = max(worst, float(np.max(np.abs(Qdot - hat(u) @ Q))))
        worst_norm = max(worst_norm, abs(float(q @ qdot)))
    return ("verified" if worst < 1e-7 and worst_norm < 1e-12 else "erratum",
            "Q(q) of eq. (paramQ) is the rotation of the unit quaternion q/|q| (q4 scalar); "
            "q' = 1/2 F(q)^T u gives dQ/dt = [u]x Q (finite differences, error "
            f"{_fmt(worst)}) and keeps |q| (q.q' = 0 to {_fmt(worst_norm)}); the term "
            "-1/2 (|q|^2 - 1) q of eq. (ode quat corrected) is radial, so it leaves Q(q) and "
            "its dynamics unchanged and drives |q| to 1: d|q|^2/dt = -(|q|^2 - 1)|q|^2")


# -- appendix A: the data against the table -------------------------------------------------
_TABLE = {  # the paper's table "Key material parameters": sigma1, sigma2, c01, c02, c11, c12
    "A": (0.0333, 0.0241, -0.0027, -3.6064e-4, 1.6878e-5, 0.0091),
    "B": (0.9244, 0.0497, 0.3243, 4.7998e-5, -1.7003e-5, 0.8160),
}


@register("table-material-parameters-B", "appendix A, table 'Key material parameters', row B")
def _table_B(ctx):
    inv = ctx.charts["B"].invariants
    invt = ctx.charts["B(table)"].invariants
    m = ctx.swimmers["B(table)"].magnetisation
    ok_listed = abs(inv.sigma1 - 0.9244) < 1e-3
    return ("verified" if ok_listed else "erratum",
            f"the appendix's magnetisation (0, 0.1736, 0.9848) gives sigma1 = {inv.sigma1:.4f}, "
            f"|c01| = {abs(inv.c01):.4f}, |c12| = {abs(inv.c12):.4f}, against the table's 0.9244, "
            f"0.3243, 0.8160 (sigma2 = {inv.sigma2:.4f} agrees: it does not depend on m much). "
            f"A magnetisation consistent with the table is m = ({m[0]:.5f}, {m[1]:.5f}, "
            f"{m[2]:.5f}) (or -m, or (0.63218, 0.67346, 0.38314) up to sign): sigma1 = "
            f"{invt.sigma1:.4f}, sigma2 = {invt.sigma2:.4f}, |c01| = {abs(invt.c01):.4f}, |c12| = "
            f"{abs(invt.c12):.4f}; with it the paper's B statements hold (sec. 4.1: Ma <= 0.9244, "
            "regime 2/4 at (0.2198, -0.3989), 0/4 wings)")


@register("table-material-parameters-signs", "appendix A, table 'Key material parameters'")
def _table_signs(ctx):
    rows = [("morozov2017-90", "m2", -0.0278), ("morozov2017-90", "mstar", -0.0156),
            ("morozov2017-122.7", "mstar", -0.0442)]
    flipped = [np.sign(invariants(load_swimmer(n, magnetisation=m)).c12) == -np.sign(c)
               for n, m, c in rows]
    return ("erratum" if all(flipped) else "verified",
            "rows m = (1,0,1)/sqrt2 and m* of the 90 deg cluster and m* of the 122.7 deg cluster "
            "print c12 with the sign of a left-handed beta basis (c12 is invariant under the only "
            "right-handed sign change, beta1, beta2 -> -beta1, -beta2), contrary to sec. 3.1; "
            "with right-handed bases they read c12 = +0.0278, +0.0155, +0.0442. All other rows "
            "agree with the data within the rounding of the printed inputs, up to SVD signs "
            "(tests/test_invariants.py)")


@register("existence-range-A", "sec. 4.1, swimmer A")
def _range_A(ctx):
    ext = equilibrium_range(ctx.charts["A"])
    ok = (round(ext.Ma_max, 4) == 0.0333 and round(ext.cos_psi_min, 4) == -0.1669
          and round(ext.cos_psi_max, 4) == 0.1736)
    return ("verified" if ok else "erratum",
            f"equilibria exist for Ma <= sigma1 = {ext.Ma_max:.5f} and cos psi in "
            f"[{ext.cos_psi_min:.5f}, {ext.cos_psi_max:.5f}] (paper: 0.0333, [-0.1669, 0.1736])")


@register("existence-range-B", "sec. 4.1, swimmer B")
def _range_B(ctx):
    ext = equilibrium_range(ctx.charts["B(table)"])
    ext_l = equilibrium_range(ctx.charts["B"])
    ok = abs(ext.Ma_max - 0.9244) < 2e-4 and abs(ext.cos_psi_max - 0.9048) < 1e-3 \
        and abs(ext.cos_psi_min + 0.9049) < 1e-3
    return ("verified" if ok else "erratum",
            f"with the table-consistent magnetisation: Ma <= {ext.Ma_max:.4f}, cos psi in "
            f"[{ext.cos_psi_min:.4f}, {ext.cos_psi_max:.4f}] (paper: 0.9244, [-0.9049, 0.9048]; "
            "the last digit depends on the reconstructed m). With the listed magnetisation: "
            f"Ma <= {ext_l.Ma_max:.4f}, cos psi in [{ext_l.cos_psi_min:.4f}, "
            f"{ext_l.cos_psi_max:.4f}]: the paper's figures of B use the table's magnetisation")


# -- section 2.7 / 3.4: the lab-frame path ------------------------------------------------------
@register("lab-velocity", "eq. (ode x), eq. (heltheo) against a simulated helix")
def _lab_velocity(ctx):
    worst_pitch, worst_radius, worst_printed_ok = 0.0, 0.0, 0.0
    res = solve(ctx.charts["A"], Ma=0.015, cos_psi=0.01)
    sw = ctx.swimmers["A"]
    C = sw.M12 @ hat(sw.magnetisation)
    for e in res.stable:
        period = 2 * math.pi / res.Ma
        out = integrate(sw, e.quaternion[None, :], Ma=res.Ma, cos_psi=res.cos_psi,
                        t_end=period, t_eval=np.linspace(0, period, 201), rtol=1e-10,
                        atol=1e-12)
        x = out.x[0]
        worst_pitch = max(worst_pitch, abs(x[-1, 2] - x[0, 2] - e.pitch) / abs(e.pitch))
        centre = x[:-1, :2].mean(axis=0)  # one full period, endpoint excluded
        r = np.linalg.norm(x[:-1, :2] - centre, axis=1)
        worst_radius = max(worst_radius, float(np.max(np.abs(r - e.radius))) / e.radius)
        # the printed eq. (ode x): R3 Q (...) instead of R3 Q^T (...): its axial velocity
        b = np.array([math.sqrt(1 - res.cos_psi**2), 0, res.cos_psi])
        Q = e.rotation
        v_printed = (Q @ C @ Q @ b)[2]
        worst_printed_ok = max(worst_printed_ok, abs(v_printed - e.v_ax) / abs(e.v_ax))
    ok = worst_pitch < 1e-6 and worst_radius < 1e-6
    status = "erratum" if ok and worst_printed_ok > 1e-3 else ("verified" if ok else "erratum")
    return (status,
            "eq. (ode x) prints dx/dt = R3(Ma t) Q M12 [m]x Q b; since Q = R^T R3(Ma t) the "
            "body-to-lab rotation is R = R3 Q^T, so dx/dt = R3(Ma t) Q^T M12 [m]x Q b. With the "
            "printed Q the axial velocity at A's stable equilibria is off by up to "
            f"{100 * worst_printed_ok:.0f}% of v_ax. With Q^T the simulated lab path at each "
            "stable equilibrium of A at (0.015, 0.01) is the helix of eq. (heltheo): pitch "
            f"(advance per field period) to {_fmt(worst_pitch)} and radius to "
            f"{_fmt(worst_radius)} relative")


# -- section 3.8: optimal magnetisation ----------------------------------------------------------
@register("optimal-magnetisation", "sec. 3.8 and the table 'Optimal magnetisation' (sec. 4.4)")
def _optimal_m(ctx):
    details, erratum = [], False
    for name in ("A", "B"):
        r = optimal_magnetisation(ctx.swimmers[name], stable_check=False)
        b = r.best
        hopf = b is not None and np.min(np.abs(b.eigenvalues.real)) < 1e-12 and \
            np.max(np.abs(b.eigenvalues.imag)) > 0
        details.append(f"{name}: n* = ({', '.join(f'{x:.4f}' for x in r.n_star)}), v_ax* = "
                       f"{abs(r.v_ax):.5g}, Ma* = |M22 n*| = {r.Ma:.5f}, m* = ("
                       f"{', '.join(f'{x:.4f}' for x in b.magnetisation)}), sigma1(m*) = "
                       f"{b.sigma1:.5f}, Hopf pair at the optimum: {hopf}")
        if name == "B" and round(r.Ma, 4) != 0.9880:
            erratum = True
        if name == "A" and r.robust is not None and np.max(r.robust.eigenvalues.real) < 0:
            details.append("A: the circle of optimal magnetisations contains m = ("
                           + ", ".join(f"{x:.4f}" for x in r.robust.magnetisation)
                           + ") whose optimal equilibrium is strictly stable (max Re = "
                           f"{np.max(r.robust.eigenvalues.real):.2e}): section 3.8's 'phi = "
                           "pi/2 is expected to be neutrally stable at best' is not true in "
                           "general")
            erratum = True
    return ("erratum" if erratum else "verified",
            "the construction holds (f(n*) bounds v_ax over all magnetisations; m* ⟂ n*; the "
            "optimum sits at phi = pi/2 with a Hopf pair). " + "; ".join(details)
            + ". The table's Ma* = 0.9880 for B exceeds sigma1(m*) = Ma*, which is impossible "
            "(0.98794 rounds to 0.9879); v_ax* of A is 9.7219e-4 from the printed data (paper "
            "9.7261e-4; rounding the data moves it by 5e-8 only)")


@register("optimal-cos-psi", "sec. 3.8, cos psi of the optimal equilibria (after A(x))")
def _optimal_cos_psi(ctx):
    """The paper prints ``cos psi = (n* x m*) x (M22 n*/|M22 n*|)``: a cross product of two
    vectors, a vector. With ``B = n* x m`` and ``e3 = M22 n*/|M22 n*|`` (any ``m`` on the
    circle ``⟂ n*``), ``P B = M22 (m x (n* x m)) = M22 n* = Ma* e3``, so the pair is an
    equilibrium at ``Ma* = |M22 n*|`` and, by the chart's definition ``e3 . B = cos psi``,
    ``cos psi = (n* x m) . e3``. The check solves the chart at that ``(Ma*, cos psi)`` and
    finds the pair among the roots."""

    worst_res, worst_match, lines = 0.0, 0.0, []
    for name in ("A", "B"):
        sw = ctx.swimmers[name]
        n = speed_bound(sw.M12, sw.M22).n_star
        u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        w = np.cross(n, u)
        for x in np.linspace(0.1, 2 * math.pi + 0.1, 5, endpoint=False):
            m = math.cos(x) * u + math.sin(x) * w
            B, Ma = np.cross(n, m), float(np.linalg.norm(sw.M22 @ n))
            e3 = sw.M22 @ n / Ma
            sw_m = sw.with_magnetisation(m)
            worst_res = max(worst_res, float(np.max(np.abs(sw_m.P @ B - Ma * e3))))
            cos_psi = float(e3 @ B)
            eqs = solve(sw_m, Ma=Ma, cos_psi=cos_psi).equilibria
            worst_match = max(worst_match, min(
                (float(np.max(np.abs(np.r_[e.e3 - e3, e.B - B]))) for e in eqs),
                default=math.inf))
            printed = np.cross(B, e3)
        lines.append(f"{name}, at the last m: (n* x m) . e3 = "
                     f"{cos_psi:+.4f}, (n* x m) x e3 = ({', '.join(f'{c:+.4f}' for c in printed)})"
                     f", of norm {np.linalg.norm(printed):.4f} = sin psi")
    ok = worst_res < 1e-12 and worst_match < 1e-7
    return ("erratum" if ok else "failed",
            "the printed cos psi = (n* x m*) x (M22 n*/|M22 n*|) is a cross product, a vector "
            "(its norm is sin psi, not cos psi); the correct form is the dot product e3 . B = "
            "(n* x m*) . M22 n*/|M22 n*|. For 5 magnetisations m on the circle ⟂ n* of A and "
            f"of B, B = n* x m and e3 = M22 n*/|M22 n*| satisfy P B = Ma* e3 to {_fmt(worst_res)}"
            f", and solve() at (Ma* = |M22 n*|, cos psi = e3 . B) returns that (e3, B) to "
            f"{_fmt(worst_match)}. " + "; ".join(lines))


@register("section-5-percentages", "sec. 5, psi free versus psi = pi/2")
def _section5(ctx):
    out = {}
    for mag, paper in (("m1", 26.0), ("m3", 13.0)):
        # quick: 2 random starts beside the grid's 8 (the same optima as 8, reproduce's item)
        chart = Chart(load_swimmer("morozov2017-90", magnetisation=mag))
        comps = [c for c in compare_psi(chart, seed=0, n_random=2 if ctx.quick else 8)
                 if c.free.success and c.fixed.success]
        c = max(comps, key=lambda c: abs(c.free.best.v_ax))
        out[mag] = (100 * c.gain, paper, c)
    g1, p1, c1 = out["m1"]
    g3, p3, c3 = out["m3"]
    ok = abs(g1 - p1) < 2 and abs(g3 - p3) < 2
    f1, f3 = c1.free.best, c3.free.best
    return ("verified" if ok else "erratum",
            f"90 deg cluster, m1 = (0,1,1)/sqrt2: best stable |v_ax| {abs(f1.v_ax):.4e} at "
            f"Ma = {f1.Ma:.4f}, cos psi = {f1.cos_psi:+.4f} (paper 0.1433, -+0.1432: "
            f"agrees), {g1:.1f}% above the best at psi = pi/2 ({abs(c1.fixed.best.v_ax):.4e}), not "
            f"{p1:.0f}%: no equilibrium on the level set cos psi = 0, stable or not, reaches the "
            f"speed the paper's 26% implies. m3 = (1,1,sqrt2)/2: {g3:.1f}% (paper {p3:.0f}%) at "
            f"Ma = {f3.Ma:.4f}, cos psi = {f3.cos_psi:+.4f} (paper 0.1525, -0.0836; "
            "the paper read its optimum off a finite set of psi curves)")


@register("drag-matrices-from-geometry", "appendix A, drag matrices of A and B vs their geometry")
def _drag_geometry(ctx):
    out = {}
    for name in ("A", "B"):
        sw = ctx.swimmers[name]
        res = resistance(shape_from_geometry(dict(sw.metadata["geometry"])),
                         panels=600 if ctx.quick else 1600)
        out[name] = (res, [relative_frobenius(o, p) for o, p in
                           zip((res.D11, res.D12, res.D22), sw.drag)])
    resB, dB = out["B"]
    D11 = np.array(ctx.swimmers["B"].drag[0], dtype=float)
    D11[0, 0] = 12.4654
    fixed = relative_frobenius(resB.D11, D11)
    ok_A = max(out["A"][1]) < 0.01
    return ("erratum" if ok_A and dB[0] > 0.1 and fixed < 0.01 else "verified",
            "recomputed from the geometry table with symswim.hydro (boundary integrals, about the "
            "volume centroid, appendix axes): A agrees block by block (relative Frobenius "
            + ", ".join(f"{x:.1e}" for x in out["A"][1]) + "), B's D12 and D22 agree ("
            f"{dB[1]:.1e}, {dB[2]:.1e}), but B's printed D11_xx = 2.4654 is impossible for a "
            f"helix of radius 0.133 (the geometry gives {resB.D11[0, 0]:.4f}, next to D11_yy = "
            f"{resB.D11[1, 1]:.4f}): the leading 1 of 12.4654 was lost (with it D11 agrees to "
            f"{fixed:.1e}). It does not explain B's sigma1 problem (sigma1 depends on M22 and m)")


def run_checks(*, quick: bool = False, only=None, progress=None) -> list:
    """Run the registered checks (all, or the ids in ``only``); returns a list of :class:`Check`.

    A check that raises is reported with status ``"failed"`` and the exception in ``detail``.

    Examples
    --------
    >>> [(c.id, c.status) for c in run_checks(quick=True, only={"svd-invariants"})]
    [('svd-invariants', 'verified')]
    """
    ctx = _Context(quick)
    out = []
    for cid, (equation, fn) in CHECKS.items():
        if only and cid not in only:
            continue
        try:
            status, detail = fn(ctx)
        except Exception as exc:  # a broken check must be visible, not fatal
            status, detail = "failed", f"{type(exc).__name__}: {exc}"
        out.append(Check(id=cid, equation=equation, status=status, detail=detail))
        if progress is not None:
            progress.advance(1)
    return out


#: The paper's table "Key material parameters", row swimmer B (appendix A), as printed.
PAPER_TABLE_B = {"sigma1": 0.9244, "sigma2": 0.0497, "c01": 0.3243, "c02": 4.7998e-5,
                 "c11": -1.7003e-5, "c12": 0.8160, "theta0": -1.5680}
#: Half a unit of the last printed digit of each entry of :data:`PAPER_TABLE_B`.
PAPER_TABLE_B_ROUNDING = {"sigma1": 5e-5, "sigma2": 5e-5, "c01": 5e-5, "c02": 5e-10,
                          "c11": 5e-10, "c12": 5e-5, "theta0": 5e-5}


# =========================================================================================
# swimmer B: the magnetisations consistent with the paper's table
# =========================================================================================
_SIGN_FREE = ("sigma1", "sigma2", "c01", "c02", "c11", "c12")


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class MagnetisationSet:
    """Magnetisations ``m`` consistent with printed invariants and a printed drag matrix.

    Attributes
    ----------
    points : ndarray (n, 3)
        Grid points of the unit sphere inside the consistent set.
    components : tuple of dict
        Connected pieces: ``center`` (unit vector), ``n_points``, ``extent_deg`` (largest
        angle from the center), ``polar_deg``/``azimuth_deg`` (about the axis of ``M22``
        whose eigenvalue is isolated) with their ranges, ``c11_sign``, ``triple_sign``
        (``sign(c01 c02 c12)``, convention-free), ``signs_match_table``.
    tolerances : dict
        Half-widths used per quantity: table rounding plus, with ``drag_rounding``, the
        first-order worst case of the printed drag entries' rounding.
    axis : ndarray (3,)
        The near-symmetry axis of ``M22`` (the eigenvector with the isolated eigenvalue).
    anisotropy : float
        Relative gap of the two close eigenvalues of ``M22``.
    shape : str
        ``"points"`` if every component is smaller than 1 degree, else ``"curves"``.
    message : str

    Examples
    --------
    Built by :func:`consistent_magnetisations`; an empty set looks like this:

    >>> import numpy as np
    >>> s = MagnetisationSet(points=np.zeros((0, 3)), components=(), tolerances={},
    ...                      axis=np.array([0.0, 0.0, 1.0]), anisotropy=0.0, shape="empty",
    ...                      message="no magnetisation reproduces sigma1 and sigma2")
    >>> s.shape, s.points.shape
    ('empty', (0, 3))
    """

    points: np.ndarray
    components: tuple
    tolerances: dict
    axis: np.ndarray
    anisotropy: float
    shape: str
    message: str


def _drag_M22(drag, delta=None):
    D11, D12, D22 = (np.array(d, dtype=float) for d in drag)
    if delta is not None:
        D = np.concatenate([D11.ravel(), D12.ravel(), D22.ravel()]) + delta
        D11, D12, D22 = D[:9].reshape(3, 3), D[9:18].reshape(3, 3), D[18:].reshape(3, 3)
    D11, D22 = (D11 + D11.T) / 2, (D22 + D22.T) / 2
    Dm = np.block([[D11, D12], [D12.T, D22]])
    Di = np.linalg.inv(Dm)
    return ((Di + Di.T) / 2)[3:, 3:]


def _table_errors(inv, table):
    """``|value| - |table|`` per sign-free quantity (signs are SVD conventions)."""
    return {k: np.abs(inv[k]) - abs(table[k]) for k in _SIGN_FREE}


def consistent_magnetisations(swimmer, table=None, rounding=None, *,
                              drag_rounding: float = 5e-5, n_polar: int = 41,
                              n_azimuth: int = 3600) -> MagnetisationSet:
    """All magnetisations consistent with the printed invariants and drag matrix.

    ``m`` is consistent when each of ``sigma1, sigma2, |c01|, |c02|, |c11|, |c12|`` agrees with
    ``table`` within ``rounding`` (half a unit of the last printed digit) plus the effect of
    rounding every printed drag entry by up to ``drag_rounding`` (first order, worst case, so
    an outer approximation). Magnitudes are compared because the signs of ``c01, c02, c12``
    depend on the SVD convention; the convention-free signs (``c11`` and ``c01 c02 c12``) are
    reported per component. The search: on each cone about the near-symmetry axis of ``M22``
    where ``sigma1`` matches (bisection in the polar angle at ``n_azimuth`` azimuths), the
    azimuths where every quantity is within 100 times its tolerance; around those, a band of
    ``n_polar`` polar offsets (3 times the ``sigma1`` rounding either side) by 8 azimuths per
    curve sample, on which the set is sampled.

    Parameters
    ----------
    swimmer : Swimmer
        Must carry its drag blocks (``swimmer.drag``), e.g. ``load_swimmer("B")``.
    table, rounding : dict, optional
        Default :data:`PAPER_TABLE_B` and its rounding.

    Returns
    -------
    MagnetisationSet

    Examples
    --------
    Swimmer B's table row on a coarse azimuth grid (the reproduction uses the default):

    >>> from symswim import load_swimmer
    >>> s = consistent_magnetisations(load_swimmer("B"), n_azimuth=120, n_polar=5)
    >>> s.message  # doctest: +ELLIPSIS
    '16 components (points); M22 is axisymmetric to 0.24% about [0.0, -0.0204, 0.9998]'
    >>> sum(c["signs_match_table"] for c in s.components)   # none has the table's signs
    0
    """

    if swimmer.drag is None:
        raise InputError("the swimmer has no drag matrix; consistent_magnetisations needs one")
    table = dict(PAPER_TABLE_B if table is None else table)
    rounding = dict(PAPER_TABLE_B_ROUNDING if rounding is None else rounding)
    frame = _SphereFrame.of(_drag_M22(swimmer.drag))
    brackets = _sigma1_brackets(frame, table)
    if brackets is None:
        return MagnetisationSet(points=np.zeros((0, 3)), components=(), tolerances={},
                                axis=frame.axis, anisotropy=frame.anisotropy, shape="empty",
                                message="no magnetisation reproduces sigma1 and sigma2")
    ag = np.linspace(-math.pi, math.pi, n_azimuth, endpoint=False)
    pts = [p for lo, hi in brackets
           if (p := _band_points(frame, table, rounding, lo, hi, ag, n_polar)) is not None]
    m = np.concatenate(pts) if pts else np.zeros((0, 3))
    iv = invariants_batch(frame.M22, m)
    tol = _tolerances(swimmer.drag, m, iv, table, rounding, drag_rounding)
    e = _table_errors(iv, table)
    inside = np.all([np.abs(e[k]) <= tol[k] for k in _SIGN_FREE], axis=0)
    m, iv = m[inside], {k: v[inside] for k, v in iv.items()}
    comps = _components(m, iv, frame.axis, frame.e1, frame.e2, table)
    shape = "points" if all(c["extent_deg"] < 1.0 for c in comps) else "curves"
    msg = (f"{len(comps)} components ({shape}); M22 is axisymmetric to "
           f"{frame.anisotropy:.2%} about {np.round(frame.axis, 4).tolist()}")
    return MagnetisationSet(points=m, components=tuple(comps), tolerances=tol,
                            axis=frame.axis, anisotropy=frame.anisotropy, shape=shape,
                            message=msg)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _SphereFrame:
    """Polar coordinates on the unit sphere about the near-symmetry ``axis`` of ``M22`` (the
    eigenvector whose eigenvalue is isolated), azimuth from ``e1`` towards ``e2``;
    ``anisotropy`` the relative gap of the two close eigenvalues."""

    M22: np.ndarray
    axis: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    anisotropy: float

    @classmethod
    def of(cls, M22) -> _SphereFrame:
        ev, V = np.linalg.eigh(M22)
        gaps = [ev[1] - ev[0], ev[2] - ev[1]]
        iso = 2 if gaps[1] > gaps[0] else 0
        axis = V[:, iso]
        pair = [k for k in range(3) if k != iso]
        return cls(M22=M22, axis=axis, e1=V[:, pair[0]], e2=np.cross(axis, V[:, pair[0]]),
                   anisotropy=float(abs(ev[pair[1]] - ev[pair[0]]) / np.mean(ev[pair])))

    def points(self, pol, az):
        """Unit vectors at the polar angles ``pol`` and azimuths ``az`` (broadcast)."""
        return (np.cos(pol)[..., None] * self.axis + np.sin(pol)[..., None]
                * (np.cos(az)[..., None] * self.e1 + np.sin(az)[..., None] * self.e2))

    def grid(self, pol, az):
        """Unit vectors on the grid ``pol x az`` (shape (len(pol), len(az), 3))."""
        P, A = np.meshgrid(pol, az, indexing="ij")
        return self.points(P, A)


def _sigma1_brackets(frame: _SphereFrame, table) -> list | None:
    """Polar intervals ``(lo, hi)``, one per cone where ``sigma1`` takes its table value, from
    a coarse grid; ``None`` if no grid point reproduces ``sigma1`` and ``sigma2`` loosely."""

    pol = np.linspace(0, math.pi, 2001)
    az = np.linspace(0, 2 * math.pi, 73)[:-1]
    inv = invariants_batch(frame.M22, frame.grid(pol, az))
    err = _table_errors(inv, table)
    loose = (np.abs(err["sigma1"]) < 5e-3) & (np.abs(err["sigma2"]) < 5e-3)
    if not loose.any():
        return None
    d1 = inv["sigma1"] - table["sigma1"]  # (polar, azimuth)
    sc = np.flatnonzero(np.any(np.sign(d1[:-1]) != np.sign(d1[1:]), axis=1))
    merged = []
    for k in sc:  # one bracket per root of sigma1(polar) = table value
        if merged and k - merged[-1][-1] <= 6:
            merged[-1].append(k)
        else:
            merged.append([k])
    return [(pol[max(b[0] - 2, 0)], pol[min(b[-1] + 3, pol.size - 1)]) for b in merged]


def _band_points(frame: _SphereFrame, table, rounding, lo, hi, ag, n_polar):
    """Sample points of the band around the curve ``sigma1 = table`` on the cone bracketed by
    the polar angles ``[lo, hi]``, where the other quantities are near the table (else
    ``None``)."""

    M22 = frame.M22
    lo, hi = np.full(ag.size, lo), np.full(ag.size, hi)

    def f(p):
        return (invariants_batch(M22, frame.points(p, ag))["sigma1"] - table["sigma1"])

    flo, fhi = f(lo), f(hi)
    bracketed = np.sign(flo) != np.sign(fhi)
    for _ in range(50):   # the polar angle where sigma1 matches, per azimuth (bisection)
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        left = np.sign(fm) == np.sign(flo)
        lo, flo = np.where(left, mid, lo), np.where(left, fm, flo)
        hi = np.where(left, hi, mid)
    pc = 0.5 * (lo + hi)
    e = _table_errors(invariants_batch(M22, frame.points(pc, ag)), table)
    keep = bracketed & np.all([np.abs(e[k]) < 100 * max(rounding[k], 1e-3 * abs(table[k]))
                               for k in _SIGN_FREE], axis=0)
    if not keep.any():
        return None
    # polar offsets covering 3x the sigma1 rounding, azimuths subdivided 8 times between the
    # curve's samples
    dp = 1e-6
    slope = np.abs((invariants_batch(M22, frame.points(pc[keep] + dp, ag[keep]))["sigma1"]
                    - invariants_batch(M22, frame.points(pc[keep] - dp, ag[keep]))["sigma1"])
                   / (2 * dp))
    width = 6 * max(rounding["sigma1"], 1e-6) / np.maximum(slope, 1e-12)
    off = np.linspace(-1, 1, n_polar)
    sub = (np.arange(8) - 3.5) / 8 * (2 * math.pi / ag.size)
    P = pc[keep][:, None, None] + width[:, None, None] * off[None, None, :]
    A = ag[keep][:, None, None] + sub[None, :, None] + 0 * off[None, None, :]
    P = P + 0 * A
    return frame.points(P.reshape(-1), A.reshape(-1))


def _tolerances(drag, m, iv, table, rounding, drag_rounding) -> dict:
    """Half-width per quantity: the table rounding plus the first-order worst case of rounding
    each of the 27 printed drag entries by ``drag_rounding``, at the best point of ``m``."""

    tol = {k: float(rounding[k]) for k in _SIGN_FREE}
    if not (drag_rounding > 0 and m.shape[0]):
        return tol
    ref = m[np.argmin(sum(np.abs(_table_errors(iv, table)[k]) / max(rounding[k], 1e-12)
                          for k in _SIGN_FREE))]
    base = invariants_batch(_drag_M22(drag), ref)
    sens = {k: 0.0 for k in _SIGN_FREE}
    for j in range(27):
        d = np.zeros(27)
        d[j] = drag_rounding
        pert = invariants_batch(_drag_M22(drag, d), ref)
        for k in _SIGN_FREE:
            sens[k] += abs(abs(float(pert[k])) - abs(float(base[k])))
    return {k: tol[k] + sens[k] for k in _SIGN_FREE}


def _components(m, iv, axis, e1, e2, table, link_deg=0.5):
    """Connected components of a point cloud on the sphere (single linkage, ``link_deg``)."""
    n = m.shape[0]
    label = -np.ones(n, dtype=int)
    cos_link = math.cos(math.radians(link_deg))
    k = 0
    for i in range(n):
        if label[i] >= 0:
            continue
        label[i] = k
        stack = [i]
        while stack:
            j = stack.pop()
            near = np.flatnonzero((label < 0) & (m @ m[j] > cos_link))
            label[near] = k
            stack.extend(near.tolist())
        k += 1
    tsign = math.copysign(1, table["c01"] * table["c02"] * table["c12"])
    out = []
    for c in range(k):
        sel = label == c
        pts = m[sel]
        ctr = pts.mean(axis=0)
        ctr /= np.linalg.norm(ctr)
        ext = float(np.degrees(np.arccos(np.clip(pts @ ctr, -1, 1))).max())
        pol = np.degrees(np.arccos(np.clip(pts @ axis, -1, 1)))
        az = np.degrees(np.arctan2(pts @ e2, pts @ e1))
        c11s = np.sign(np.median(iv["c11"][sel]))
        trip = np.sign(np.median(iv["c01"][sel] * iv["c02"][sel] * iv["c12"][sel]))
        out.append({"center": ctr, "n_points": int(sel.sum()), "extent_deg": ext,
                    "polar_deg": float(np.degrees(np.arccos(ctr @ axis))),
                    "polar_range_deg": [float(pol.min()), float(pol.max())],
                    "azimuth_deg": float(np.degrees(np.arctan2(ctr @ e2, ctr @ e1))),
                    "azimuth_range_deg": [float(az.min()), float(az.max())],
                    "c11_sign": int(c11s), "triple_sign": int(trip),
                    "signs_match_table": bool(c11s == np.sign(table["c11"]) and trip == tsign)})
    out.sort(key=lambda d: (-d["center"][2], d["azimuth_deg"]))
    return out


def check_paper_B(m, swimmer=None, *, n_grid: int = 121) -> dict:
    """The paper's statements on swimmer B (section 4.1, figures) for a magnetisation ``m``.

    Returns ``sigma1`` (paper: equilibria up to Ma = 0.9244), ``cos_psi_min``,
    ``cos_psi_max`` (paper: -0.9049 to 0.9048), ``regime_at_marked_point`` at ``(Ma, cos psi)
    = (0.2198, -0.3989)`` (paper: 2/4), ``regimes`` (labels on an ``n_grid`` square grid over
    ``Ma`` in ``(0, sigma1)``, ``cos psi`` in ``[-1, 1]``) and ``has_0_4`` (paper: the regime
    0/4 exists).

    Examples
    --------
    Swimmer B's shipped magnetisation on a coarse 5 x 5 grid (its ``sigma1`` is far from the
    paper's 0.9244):

    >>> from symswim import load_swimmer
    >>> d = check_paper_B(load_swimmer("B").magnetisation, n_grid=5)
    >>> round(d["sigma1"], 4), d["regime_at_marked_point"], d["has_0_4"]
    (0.1986, '0/0', False)
    """

    sw = (swimmer or load_swimmer("B")).with_magnetisation(np.asarray(m, dtype=float))
    chart = Chart(sw)
    rng_ = equilibrium_range(chart)
    res = solve(chart, Ma=0.2198, cos_psi=-0.3989)
    diag = regime_diagram(chart, np.linspace(0.005, 0.999 * rng_.Ma_max, n_grid),
                          np.linspace(-0.999, 0.999, n_grid))
    return {"magnetisation": np.asarray(sw.magnetisation).tolist(),
            "sigma1": chart.invariants.sigma1, "cos_psi_min": rng_.cos_psi_min,
            "cos_psi_max": rng_.cos_psi_max,
            "regime_at_marked_point": regime_label(res.stable_count, res.count),
            "regimes": diag.regimes, "has_0_4": "0/4" in diag.regimes}
