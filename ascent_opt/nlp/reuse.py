"""Build once, solve many: problems of one structure share one NLP and one IPOPT solver.

A dispersion or a trade study solves the same problem many times with a few numbers
changed. Everything that makes the NLP's shape (the phases, the mesh, the steering, the
masses, the targets, the model and its atmosphere) is the same in every case; the numbers
that vary are NLP parameters of a parametric build (:func:`ascent_opt.nlp.assembly.build`
with ``parametric=True``): each phase's stage parameters (thrust, mass flow, exit area,
reference area, lift-curve slope), the fixed burn durations and the path-limit values.
:class:`SolverCache` keeps, per structure, the assembled NLP and its ``nlpsol`` Function,
so a case costs the IPOPT iterations and no assembly, no solver construction and no guess
flight.

A constant drag coefficient is a model parameter (``drag_factor``), so it is blanked in
the structure and varies like the other stage numbers; a C_D(Mach) table is what its model
is built with. Where the model's drag is ``C_D(M) q S`` and its lift
``C_N_alpha sin(alpha) q S`` (the bundled ``flat``, ``cartesian`` and ``round`` models,
without airframe data), a stage whose table is a positive multiple k of one met before is
folded into it: the case is solved as the problem with that table, the reference area
times k and the lift-curve slope divided by k, which has the same dynamics (to rounding).
Other tables are another structure.

The cache keeps the finished cases of each structure; a case starts from the nearest
one (its parameters relative to the structure's first case, in the 2-norm) with its
multipliers (IPOPT ``warm_start_init_point``), or from the structure's own guess. A frozen
cache (:meth:`SolverCache.freeze`) adds no structure and no finished case: every case
then starts from what was there when it froze, so a case's answer does not depend on
which cases a worker ran before it (how :func:`ascent_opt.study.study` keeps its tables
the same serially, on local workers and on a cluster).

Only the solve on a mesh is shared; the reading of the solution, the re-flight, the
verdict and the mesh refinement are each case's own (:func:`ascent_opt.nlp.optimize.solve`,
``reuse=``). A reused solve that does not converge is solved again from scratch, so a
failure's status and diagnosis are those of a rebuilt solve.
"""

import dataclasses
import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..interrupt import in_thread, interruptible
from ..models import dynamics
from ..models.aero import drag_ratio
from ..pathlimits import PATH_LIMITS
from ..phases import plan_phases
from .assembly import build, parameter_values, per_phase

#: Models whose drag coefficient may be folded into the reference area (their drag is
#: C_D(M) q S and their normal force C_N_alpha sin(alpha) q S; nothing else uses S).
FOLDABLE = ("flat", "cartesian", "round")
_BUNDLED = {k: dynamics.MODELS[k] for k in FOLDABLE}
#: Stage inputs that are NLP parameters (through the stage parameter vector and the
#: fixed burn durations): blanked in the structure key.
STAGE_PARAMETERS = ("thrust_vac", "isp_vac", "thrust_sl", "reference_area", "lift_curve_slope")
#: Path limits whose value is an NLP parameter (the others bound controls).
LIMIT_PARAMETERS = tuple(pl.field for pl in PATH_LIMITS if pl.nlp_row)
#: IPOPT options of a warm-started solve: start at the given point and multipliers,
#: pushed off the bounds as little as possible.
WARM_IPOPT = {"warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
              "warm_start_bound_frac": 1e-9, "warm_start_slack_bound_push": 1e-9,
              "warm_start_slack_bound_frac": 1e-9, "warm_start_mult_bound_push": 1e-9}
WARM_STARTS = ("nearest", "guess")


@dataclass
class Finished:
    """A finished case of a structure: its parameters and its optimum (scaled)."""

    p: np.ndarray
    z: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray


@dataclass
class Entry:
    """One structure: the parametric NLP (built from its first case), its solvers (cold;
    warm-started, made when first needed) and its finished cases."""

    built: object
    solver: ca.Function
    options: dict
    warm_solver: ca.Function = None
    finished: list = field(default_factory=list)

    def warm(self):
        if self.warm_solver is None:
            self.warm_solver = _nlpsol(self.built, {**self.options, **WARM_IPOPT})
        return self.warm_solver


@dataclass(frozen=True)
class Parametric:
    """How a shared NLP reads a problem: :meth:`values` gives the (folded) problem's
    structure and its NLP parameters, so that a sensitivity can tell whether an input is a
    parameter and how the parameters move with it."""

    references: dict  # the cache's drag-table references when the case was solved
    steering: str
    parameters: tuple
    trim: bool

    def values(self, problem):
        """``(structure, nlp["p"])`` of ``problem`` on this NLP."""
        folded = problem if self.trim else fold_drag(problem, self.references)
        return (structure(folded, shared_inputs(self.trim)),
                parameter_values(folded, self.steering, self.parameters))


@dataclass
class Reused:
    """A solve on a shared NLP: what :func:`ascent_opt.nlp.optimize.solve` reads back."""

    built: object
    result: dict
    stats: dict
    p: np.ndarray
    build_seconds: float
    solve_seconds: float
    parametric: Parametric


class SolverCache:
    """Per structure, the assembled parametric NLP and its IPOPT solver; pass it (or
    ``True``, a fresh one) as ``solve(..., reuse=)``.

    Parameters
    ----------
    warm_start : str
        ``"nearest"`` (default): start from the finished case of the structure nearest in
        its parameters, with its multipliers; ``"guess"``: from the case's own simulated
        guess, as a rebuilt solve starts.
    multipliers : bool
        With ``"nearest"``, also start IPOPT's multipliers there (warm_start_init_point).
    max_entries : int
        Structures kept (the least recently used is dropped).
    max_finished : int
        Finished cases kept per structure (the oldest is dropped).
    tol : float
        IPOPT's ``tol`` of the shared solves when the caller sets none (see
        :func:`ascent_opt.nlp.optimize.solve`).
    same_mesh : bool
        A case starts on the mesh the structure's first verified case needed (its
        refinement of the given mesh) instead of the given one: one solve instead of two
        where the cases need the same refinement, as dispersions do. A case that alone would
        have verified on the given mesh then ends on the finer one (verified all the same,
        its answer within that mesh's discretization of the coarser one's); ``False``: every
        case starts on the given mesh, as a rebuilt solve does.
    """

    def __init__(self, warm_start="nearest", multipliers=True, max_entries=32,
                 max_finished=512, tol=1e-10, same_mesh=True):
        if warm_start not in WARM_STARTS:
            raise ValueError(f"warm_start = {warm_start!r}: must be one of "
                             + ", ".join(map(repr, WARM_STARTS)))
        self.warm_start, self.multipliers = warm_start, bool(multipliers)
        self.max_entries, self.max_finished = int(max_entries), int(max_finished)
        self.tol = float(tol)
        self.same_mesh = bool(same_mesh)
        self.entries = OrderedDict()
        self.references = {}  # stage index -> the drag coefficients met first
        self.meshes = {}  # (structure, first mesh, steering) -> the mesh a case verified on
        self.frozen = False
        self.builds = self.hits = self.misses = 0

    def __repr__(self):
        return (f"<SolverCache {len(self.entries)} structures, {self.builds} builds, "
                f"{self.hits} reused solves{', frozen' if self.frozen else ''}>")

    def freeze(self):
        """Add no structure, no drag-coefficient reference and no finished case from now
        on: a case's answer then depends on the case and what was cached, not on the
        order of the cases."""
        self.frozen = True

    # -- the structure of a problem

    def fold(self, problem):
        """``problem`` with each stage's drag coefficient folded into a reference met
        before (see the module docstring); the problem itself where none applies."""
        return fold_drag(problem, self.references, learn=not self.frozen)

    def key(self, problem, method, steering, objective, targets, options, trim=False):
        """What must be equal for two (folded) problems to share an NLP: the problem with
        its parametric numbers blanked (``trim``: not the reference area and lift-curve
        slope), the mesh, the steering, the callables (by identity), the IPOPT options."""
        plan = plan_phases(problem, steering)
        return (structure(problem, shared_inputs(trim)), per_phase(method, len(plan)), steering,
                objective, targets, tuple(sorted((k, repr(v)) for k, v in options.items())))

    # -- the mesh a structure's cases end on

    def _mesh_key(self, problem, method, steering):
        plan = plan_phases(problem, steering)
        return (structure(self.fold(problem)), repr(per_phase(method, len(plan))), steering)

    def mesh_for(self, problem, method, steering):
        """The mesh a finished case of this structure, started on ``method``, was verified
        on (the refinement it needed), or None: the next case starts there (``same_mesh``)."""
        if not self.same_mesh:
            return None
        return self.meshes.get(self._mesh_key(problem, method, steering))

    def remember_mesh(self, problem, method, steering, final):
        """Record that a case started on ``method`` was verified on the mesh ``final``."""
        if not self.frozen:
            self.meshes.setdefault(self._mesh_key(problem, method, steering), final)

    # -- solving

    def solve(self, problem, method, steering, options, objective=None, targets=None,
              guess=None):
        """Solve ``problem`` on a shared NLP: a :class:`Reused`, or None when it cannot be
        shared (a frozen cache without its structure) or did not converge (solve it
        afresh). ``guess``: the case's guess (None, or a trajectory cut into its phases:
        :func:`ascent_opt.nlp.assembly.guess`)."""
        t0 = time.perf_counter()
        trim = trim_sensitive(problem, objective, targets)
        folded = problem if trim else self.fold(problem)
        key = self.key(folded, method, steering, objective, targets, options, trim)
        entry = self.entries.get(key)
        if entry is None:
            if self.frozen:
                self.misses += 1
                return None
            built, _, _ = build(folded, method, steering, guess, objective=objective,
                                targets=targets, parametric=True)
            entry = Entry(built, _nlpsol(built, options), dict(options))
            self.entries[key] = entry
            self.builds += 1
            while len(self.entries) > self.max_entries:
                self.entries.popitem(last=False)
            p = built.p0
            solver, args = entry.solver, {"x0": built.x0}
        else:
            self.entries.move_to_end(key)
            built = entry.built
            p = parameter_values(folded, steering, built.parameters)
            solver, args = self._start(entry, p, folded, method, steering, objective,
                                       targets, guess)
            self.hits += 1
        build_s = time.perf_counter() - t0
        t1 = time.perf_counter()
        with interruptible():
            res = solver(lbx=built.lbx, ubx=built.ubx, lbg=built.lbg, ubg=built.ubg, p=p,
                         **args)
        solve_s = time.perf_counter() - t1
        stats = solver.stats()
        if not (stats.get("success", False) and stats.get("return_status") in (
                "Solve_Succeeded", "Solved_To_Acceptable_Level")):
            return None
        res = {k: np.asarray(v).ravel() for k, v in res.items()}
        if not self.frozen:
            entry.finished.append(Finished(p, res["x"], res["lam_g"], res["lam_x"]))
            del entry.finished[:-self.max_finished]
        return Reused(built, res, stats, p, build_s, solve_s,
                      Parametric({i: tuple(r) for i, r in self.references.items()},
                                 steering, built.parameters, trim))

    def _start(self, entry, p, folded, method, steering, objective, targets, guess):
        """``(solver, initial point arguments)`` of a case on a known structure: the
        nearest finished case's point (and multipliers), else the case's own guess."""
        built = entry.built
        if self.warm_start == "nearest" and entry.finished:
            ref = np.maximum(np.abs(entry.built.p0), 1e-12)
            d = [float(np.sum(((f.p - p) / ref) ** 2)) for f in entry.finished]
            near = entry.finished[int(np.argmin(d))]
            if self.multipliers:
                return entry.warm(), {"x0": near.z, "lam_g0": near.lam_g,
                                      "lam_x0": near.lam_x}
            return entry.solver, {"x0": near.z}
        own, _, _ = build(folded, method, steering, guess, objective=objective,
                          targets=targets, scale=built.scale, parametric=True)
        return entry.solver, {"x0": own.x0 * own.var_scale / built.var_scale}


def _nlpsol(built, options):
    return in_thread(ca.nlpsol, "ascent", "ipopt", built.nlp,
                     {"ipopt": options, "print_time": False, "error_on_fail": False})


def trim_sensitive(problem, objective=None, targets=None):
    """Whether the NLP reads the trim gimbal angle (airframe data and ``max_gimbal_angle``
    in force, or callables that may read any output): its moment Function holds the
    stage's reference area and lift-curve slope as constants
    (:func:`ascent_opt.models.moments.moment_function`), so they are no parameters then
    and no drag coefficient is folded into them."""
    if all(s.airframe is None for s in problem.vehicle.stages):
        return False
    return (objective is not None or targets is not None
            or _finite(problem.limits.max_gimbal_angle))


def shared_inputs(trim):
    """The stage inputs that are NLP parameters (blanked in the structure key): not the
    reference area and lift-curve slope where the NLP reads the trim angle
    (:func:`trim_sensitive`)."""
    return STAGE_PARAMETERS[:3] if trim else STAGE_PARAMETERS


def structure(problem, blank=STAGE_PARAMETERS):
    """The problem as nested tuples with its parametric numbers blanked (the stage inputs
    ``blank`` and a constant drag coefficient; the values of the path limits in force,
    which only say that they are): equal for problems one parametric NLP serves.
    ``blank=None``: nothing blanked, every number of the problem kept."""
    exact = blank is None

    def freeze(obj, path=()):
        if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
            out = [type(obj).__name__]
            for f in dataclasses.fields(obj):
                v = getattr(obj, f.name)
                if exact:
                    pass
                elif type(obj).__name__ == "Stage" and f.name in blank:
                    v = None
                elif (type(obj).__name__ == "Stage" and f.name == "drag_coefficient"
                      and np.isscalar(v)):
                    v = "constant"  # the parameter drag_factor
                elif type(obj).__name__ == "Limits" and f.name in LIMIT_PARAMETERS:
                    v = "in force" if _finite(v) else "none"
                out.append((f.name, freeze(v, (*path, f.name))))
            return tuple(out)
        if isinstance(obj, (list, tuple)):
            return tuple(freeze(v, path) for v in obj)
        if isinstance(obj, dict):
            return tuple(sorted((str(k), freeze(v, path)) for k, v in obj.items()))
        if isinstance(obj, np.ndarray):
            return (obj.shape, tuple(obj.ravel().tolist()))
        if isinstance(obj, float):
            return repr(obj)  # -0.0 and nan are themselves; 1 and 1.0 are not equal here
        return obj if _hashable(obj) else repr(obj)
    return freeze(problem)


def fold_drag(problem, references, learn=False):
    """``problem`` with each stage's C_D(Mach) table folded into a positive multiple of it
    in ``references`` (stage index -> the tables met first; ``learn``: a table without one
    is added), the reference area times the multiple and the lift-curve slope divided by it
    (the same dynamics); the problem itself where none applies."""
    if (problem.model not in FOLDABLE or dynamics.MODELS.get(problem.model)
            is not _BUNDLED[problem.model]):
        return problem
    stages, changed = [], False
    for i, st in enumerate(problem.vehicle.stages):
        if np.isscalar(st.drag_coefficient):  # a parameter already: nothing to fold
            stages.append(st)
            continue
        refs = references.setdefault(i, []) if learn else references.get(i, ())
        for ref in refs:
            k = drag_ratio(st.drag_coefficient, ref)
            if k is not None:
                break
        else:
            k, ref = 1.0, st.drag_coefficient
            if learn:
                refs.append(ref)
        if k != 1.0:
            st = dataclasses.replace(st, drag_coefficient=ref,
                                     reference_area=st.reference_area * k,
                                     lift_curve_slope=st.lift_curve_slope / k)
            changed = True
        stages.append(st)
    if not changed:
        return problem
    return problem.replace(vehicle=dataclasses.replace(problem.vehicle, stages=tuple(stages)))


def _finite(v):
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return True


def _hashable(obj):
    try:
        hash(obj)
        return True
    except TypeError:
        return False
