"""Ipopt (bundled with CasADi) options shared by every NLP of symswim: one quiet base set,
with each problem's tolerances and iteration limit on top."""

from __future__ import annotations

from typing import Any

__all__ = ["QUIET", "ipopt_options"]

#: Ipopt and CasADi print nothing (banner, iterations, timings, and the evaluation warnings
#: such as "NaN detected" at a trial point, which Ipopt handles by backtracking).
QUIET = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
         "show_eval_warnings": False}


def ipopt_options(*, tol: float | None = None, max_iter: int | None = None,
                  **options: Any) -> dict[str, Any]:
    """Options for ``casadi.nlpsol(..., "ipopt", ...)``: :data:`QUIET` plus ``ipopt.tol``,
    ``ipopt.max_iter`` and any other option given by its CasADi name, for example
    ``ipopt_options(tol=1e-10, **{"ipopt.constr_viol_tol": 1e-10})``.

    Parameters
    ----------
    tol : float, optional
        Ipopt's convergence tolerance ``ipopt.tol``.
    max_iter : int, optional
        Ipopt's iteration limit ``ipopt.max_iter``.
    **options
        Further options by their CasADi names; they override the quiet base set.

    Returns
    -------
    dict
        A new dictionary (:data:`QUIET` is not modified).

    Examples
    --------
    >>> opts = ipopt_options(tol=1e-10, max_iter=50)
    >>> opts["ipopt.tol"], opts["ipopt.max_iter"], opts["ipopt.print_level"]
    (1e-10, 50, 0)
    """
    out = dict(QUIET)
    if tol is not None:
        out["ipopt.tol"] = float(tol)
    if max_iter is not None:
        out["ipopt.max_iter"] = int(max_iter)
    out.update(options)
    return out
