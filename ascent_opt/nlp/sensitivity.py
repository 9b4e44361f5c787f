"""How the optimum moves with the problem's numbers: the first-order sensitivity of the
optimal objective to any input, from one solution and its multipliers.

By the envelope theorem the derivative of the optimal value with respect to a number h of
the problem is the partial derivative of the Lagrangian at the optimum,

    dQ*/dh = dQ/dh + sign s (lam_g' d(g - b_g)/dh + lam_x' d(z - b_x)/dh)

(Q the objective quantity, J = sign Q / s the NLP's objective, b the bounds the
multipliers lam act on; z, lam held at the optimum). The NLP is assembled again for the
problem with h moved either way, with the optimum's guess and state scales so that its
variables mean the same, and the Lagrangian is differenced there: two assemblies per input,
no solve. The same as differentiating through CasADi parameters, but it covers every
number of a problem (masses, drag coefficients, limits, targets), not only those that
were made parameters.

A solution of a shared parametric NLP (``solve(..., reuse=)``, as studies solve) carries
IPOPT's parameter multipliers lam_p = -dL/dp: for an input that only moves parameters
(thrusts, Isp, reference areas, drag coefficients, limit values) the rate is then
-sign s lam_p' dp/dh, with dp/dh differenced through the problem-to-parameter map alone (no
assembly); other inputs are differenced through the Lagrangian as above.
"""

import casadi as ca
import numpy as np

from .assembly import build


class SensitivityError(ValueError):
    """The solution cannot be differentiated (not converged, or the structure changed)."""


def objective_rate(solution, perturbed, step):
    """d(optimal objective) / dh at h = 0 (objective unit per unit of h).

    Parameters
    ----------
    solution : Solution
        A converged solution (its ``raw`` multipliers, guess and scales are used).
    perturbed : callable
        ``perturbed(h) -> Problem``: the solution's problem with one number moved by h
        (same phases and mesh).
    step : float
        The central-difference step in h (the Lagrangian is smooth in it; a relative step
        of about 1e-6 of the number is a good choice).
    """
    raw = solution.raw
    if not solution.converged or "guess" not in raw:
        raise SensitivityError("sensitivities need a converged solution of solve()")
    if "lam_p" in raw:
        rate = _parameter_rate(solution, perturbed, step)
        if rate is not None:
            return rate
    z = raw["z"]
    lam_g, lam_x = raw["lam_g"], raw["lam_x"]
    sign = raw["obj_sign"]
    phi = []
    for h in (-step, step):
        problem = perturbed(h)
        built, plan, _ = build(problem, solution.method, solution.steering, raw["guess"],
                               objective=solution.objective_function,
                               targets=solution.targets_function, scale=raw["scale"])
        if (_structure(plan) != _structure(solution.plan) or built.lbx.shape != z.shape
                or built.lbg.shape != lam_g.shape):
            raise SensitivityError(
                f"moving the input by {h:g} changes the NLP's structure (phases or mesh): "
                "no derivative at this point")
        fg = ca.Function("fg", [built.nlp["x"]], [built.nlp["f"], built.nlp["g"]])
        f, g = (np.asarray(v).ravel() for v in fg(z))
        quantity = built.obj_sign * built.obj_scale * float(f[0])
        phi.append(quantity + sign * raw["obj_scale"] * (
            _bound_term(lam_g, g, built.lbg, built.ubg)
            + _bound_term(lam_x, z, built.lbx, built.ubx)))
    return (phi[1] - phi[0]) / (2.0 * step)


def _parameter_rate(solution, perturbed, step):
    """The rate from the parameter multipliers of a shared NLP, or None where moving the
    input changes more than the NLP's parameters."""
    raw = solution.raw
    parametric = raw["parametric"]
    key, _ = parametric.values(solution.problem)
    p = []
    for h in (-step, step):
        moved_key, moved_p = parametric.values(perturbed(h))
        if moved_key != key:
            return None
        p.append(moved_p)
    dp = (p[1] - p[0]) / (2.0 * step)
    return -raw["obj_sign"] * raw["obj_scale"] * float(raw["lam_p"] @ dp)


def _structure(plan):
    """What must not change for the NLP's variables to keep their meaning (the numbers of
    a phase, its masses and fixed durations, may change)."""
    return tuple((p.name, p.stage, p.vertical, p.steer, p.coast, p.ends_at_pitchover,
                  p.kick_after, p.law, p.duration is None, p.end_mass is None,
                  p.drop_after > 0, p.ends_at[:1]) for p in plan)


def _bound_term(lam, value, lower, upper):
    """lam' (value - b), b the bound each multiplier acts on (upper where lam > 0)."""
    bound = np.where(lam > 0, upper, lower)
    bound = np.where(np.isfinite(bound), bound, value)  # no bound there: no term
    return float(lam @ (value - bound))
