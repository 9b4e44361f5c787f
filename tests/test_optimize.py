"""Tests of :func:`ascent_opt.nlp.optimize.solve`: published and analytic optima, agreement between
transcriptions, convergence order, active and infeasible limits, costates, warm starts, CLI.

References and tolerances
-------------------------
* COPS 3.0 Goddard rocket, ``problems/goddard_cops.toml``: Dolan, More, Munson, *Benchmarking
  optimization software with COPS 3.0*, ANL/MCS-TM-273 (2004): h(T) = 1.01283 for nh = 50..400;
  asserted to rel. 1e-4 (the 5 published digits). Final time 0.1988 (peer scripts: CasADi Opti
  trapezoidal N = 400, rockit, dymos; /work/shared/peers/README.md, problem A).
* ascent200, ``problems/ascent200.toml`` (peer README, problem B): V(tf) ~ 5102.4 m/s,
  tf ~ 285.5 s, q limit active with a throttle bucket, n_axial peaks at 4.8 = 0.3 * 1.6 * 10,
  |alpha| peaks near 18 deg; asserted to 0.05 % (speed), 1 % (time, the peers spread 0.5 %).
* Rocket equation, vertical ascent without drag in constant gravity, full thrust to depletion:
  V = c ln(m0/m) - g t,  h = (c / mdot) (m0 - m - m ln(m0/m)) - g t^2 / 2  (Tsiolkovsky; e.g.
  Curtis, *Orbital Mechanics for Engineering Students*, sec. 11.3); asserted to rel. 1e-6.
  Its costates (Pontryagin, free final time, H = 0): lambda_V = 1, lambda_h = 0,
  lambda_m = (T/m - g) / mdot.
* Convergence orders: trapezoidal 2, Hermite-Simpson 4 (Betts 2010, sec. 4.6.6), Radau with
  d points 2d - 1 (Hairer & Wanner 1996, Thm. IV.5.2).

A converging solve here takes under a second on 2 cores, an infeasible one (IPOPT proving
infeasibility, then the elastic re-solve that names the violated limit) 1-5 s; the solutions
several tests read are module-scoped fixtures.
"""

import dataclasses
import json
import math

import casadi as ca
import numpy as np
import pytest

from ascent_opt import (
    Earth,
    HermiteSimpson,
    Problem,
    Radau,
    SolveError,
    Stage,
    Trapezoidal,
    Vehicle,
    cli,
    load_problem,
    solve,
)
from ascent_opt.models.binding import model_for, stage_parameters
from ascent_opt.problem import PROBLEMS_DIR

COPS_GODDARD_HF = 1.01283  # Dolan, More, Munson (2004)
ASCENT200_VF = 5102.4  # m/s, peer README (CasADi Opti, rockit, dymos agree to < 0.01 %)
ASCENT200_TF = 285.5  # s, peer README
Q_MAX = 40e3  # Pa, ascent200 limit
N_MAX = 5.0  # ascent200 axial load-factor limit
ON_LIMIT = 1e-6  # "at the nodes": the limit holds to IPOPT's constraint tolerance (1e-8 scaled)
ACTIVE = 1e-3  # "active": the largest node value is within 0.1 % of the limit
MESH = HermiteSimpson(60)  # ascent200: 0.3 s per cold solve, V(tf) 0.01 % below the peers
G = 9.81  # m/s^2, rocket-equation problem


def node_max(solution, output):
    """Largest value of a model output over every collocation point of every phase."""
    return max(float(np.max(ph.outputs[output])) for ph in solution.phases)


def throttle_at_points(phase):
    """Throttle at the points where the dynamics are collocated (linear between control
    nodes, which is what Hermite-Simpson uses at the midpoints; Radau's coincide)."""
    return np.interp(phase.point_time, phase.control_time, phase.controls["throttle"])


def min_throttle_on_arc(solution, output, limit):
    """Smallest throttle over the points where ``output`` is within ACTIVE of ``limit``."""
    values = []
    for ph in solution.phases:
        on = ph.outputs[output] >= limit * (1 - ACTIVE)
        if np.any(on):
            values.append(float(np.min(throttle_at_points(ph)[on])))
    return min(values)


def max_abs_alpha_deg(solution):
    return max(math.degrees(float(np.max(np.abs(ph.controls["alpha"]))))
               for ph in solution.phases)


# ---------------------------------------------------------------- problems and solutions


@pytest.fixture(scope="module")
def goddard():
    return load_problem("goddard_cops")


@pytest.fixture(scope="module")
def ascent():
    return load_problem("ascent200")


@pytest.fixture(scope="module")
def goddard_trapezoidal(goddard):
    return solve(goddard, Trapezoidal(400))


@pytest.fixture(scope="module")
def goddard_hs(goddard):
    return solve(goddard, HermiteSimpson(100))


@pytest.fixture(scope="module")
def free_hs(ascent):
    return solve(ascent, MESH)


@pytest.fixture(scope="module")
def free_radau(ascent):
    return solve(ascent, Radau(20, 4))


@pytest.fixture(scope="module")
def gravity_turn(ascent):
    return solve(ascent, MESH, "gravity_turn")


HAND_PITCHOVER = (300.0, 11.0)  # m/s, deg: feasible, near the optimum (288.3 m/s, 10.97 deg)


@pytest.fixture(scope="module")
def hand_turn(ascent):
    v, d = HAND_PITCHOVER
    fixed = ascent.replace(pitchover_speed_bounds=(v, v), pitchover_angle_bounds=(d, d))
    return solve(fixed, MESH, "gravity_turn")


def with_limits(problem, **limits):
    return problem.replace(limits=dataclasses.replace(problem.limits, **limits))


@pytest.fixture(scope="module")
def q20(ascent):
    return solve(with_limits(ascent, max_dynamic_pressure=20e3), MESH)


@pytest.fixture(scope="module")
def n3(ascent):
    return solve(with_limits(ascent, max_axial_load_factor=3.0), MESH)


def rocket(min_throttle=1.0, thrust_to_weight=1.5, mass_ratio=2.0, isp=300.0, m0=1e5):
    """Vertical, drag-free (S = 0), constant-g ascent burning to depletion; maximize V(tf).
    Defaults: c = 2943 m/s, t_b = 100 s, V_f = 1058.93 m/s, h_f = 41256.78 m."""
    stage = Stage(dry_mass=m0 / mass_ratio, propellant_mass=m0 * (1 - 1 / mass_ratio),
                  thrust_vac=thrust_to_weight * m0 * G, isp_vac=isp, reference_area=0.0,
                  min_throttle=min_throttle, name="motor")
    return Problem(vehicle=Vehicle((stage,)), name="rocket_equation", model="flat",
                   flat_gravity="constant", earth=Earth(g0=G), steering="vertical",
                   objective="maximize final_speed", max_time=1000.0)


def rocket_exact(problem, t=None):
    """Closed-form (V, h, m) at time t of full thrust (default: burn-out)."""
    st = problem.vehicle.stages[0]
    c = st.isp_vac * problem.earth.g0
    mdot = st.thrust_vac / c
    m0 = problem.vehicle.liftoff_mass
    t = st.propellant_mass / mdot if t is None else t
    m = m0 - mdot * t
    v = c * math.log(m0 / m) - G * t
    h = c / mdot * (m0 - m - m * math.log(m0 / m)) - G * t**2 / 2
    return v, h, m


# ---------------------------------------------------------------- 1. COPS Goddard


def test_goddard_trapezoidal_400_matches_cops(goddard_trapezoidal):
    """Measured: h(T) = 1.0128366 (rel. 6.5e-6 from COPS), m_f - 0.6 = -9e-9, T = 0.198848."""
    sol = goddard_trapezoidal
    assert sol.success and sol.status == "Solve_Succeeded"
    h_final = 1.0 + sol.objective  # the state h is the altitude above R = 1
    assert h_final == pytest.approx(COPS_GODDARD_HF, rel=1e-4)
    assert sol.final["h"] == pytest.approx(sol.objective, rel=1e-12)
    assert sol.final["m"] == pytest.approx(0.6, abs=1e-6)  # all propellant burnt: m_f = m_c m_0
    assert 0.1988 <= sol.final_time <= 0.1990


def test_goddard_hermite_simpson_agrees(goddard_hs, goddard_trapezoidal):
    """Measured: HS(100) h(T) = 1.0128369, 2.7e-7 above trapezoidal(400); T = 0.198854."""
    sol = goddard_hs
    assert sol.success and sol.status == "Solve_Succeeded"
    assert 1.0 + sol.objective == pytest.approx(COPS_GODDARD_HF, rel=1e-4)
    assert abs(sol.objective - goddard_trapezoidal.objective) < 2e-6
    assert sol.final["m"] == pytest.approx(0.6, abs=1e-6)
    assert 0.1988 <= sol.final_time <= 0.1990


@pytest.mark.parametrize("name", ["goddard_trapezoidal", "goddard_hs"])
def test_goddard_resimulation_final_error(name, request):
    """Re-flown with CVODES: measured |dh| 3.1e-7 (trapezoidal 400), 4.4e-9 (HS 100);
    |dV| 1.9e-6, 1.8e-8 (units of sqrt(g0 h0))."""
    sol = request.getfixturevalue(name)
    err = sol.resim_final_error
    print(f"{name}: resimulation final error {err}")
    assert abs(err["h"]) < 1e-5
    assert abs(err["V"]) < 1e-4
    assert abs(err["m"]) < 1e-6


# ---------------------------------------------------------------- 2. ascent200, two methods


def test_ascent200_methods_agree_with_peers(free_hs, free_radau):
    """Measured: HS(60) 5101.87 m/s, tf 284.3 s; Radau(20, 4) 5102.21 m/s, tf 285.0 s."""
    for sol in (free_hs, free_radau):
        assert sol.success and sol.status == "Solve_Succeeded"
        assert sol.final["V"] == pytest.approx(ASCENT200_VF, rel=5e-4)
        assert sol.objective == pytest.approx(sol.final["V"], rel=1e-12)
        assert sol.final_time == pytest.approx(ASCENT200_TF, rel=1e-2)
        assert sol.final["h"] == pytest.approx(200e3, abs=1e-3)
        assert abs(sol.final["gamma"]) < 1e-8
        assert sol.final["m"] == pytest.approx(12000.0, abs=0.01)  # all propellant used
    assert free_hs.objective == pytest.approx(free_radau.objective, rel=5e-4)


@pytest.mark.parametrize("name", ["free_hs", "free_radau"])
def test_ascent200_limits_and_throttle_bucket(name, request):
    """q <= 40 kPa at every node and active; the throttle drops below 1 on the q arc; the axial
    load factor peaks at 4.8 (throttle floor near burn-out), below its 5 g limit.
    Measured: max q 40000.0003 Pa (HS), 40000.00005 Pa (Radau); throttle minimum on the q arc
    0.861 (HS), 0.875 (Radau); the node of max q is the arc's exit, where the throttle is
    already back at 1.0, so the bucket is checked over the whole arc; n max 4.8000004."""
    sol = request.getfixturevalue(name)
    q = node_max(sol, "dynamic_pressure")
    assert q <= Q_MAX * (1 + ON_LIMIT)
    assert q >= Q_MAX * (1 - ACTIVE)
    assert min_throttle_on_arc(sol, "dynamic_pressure", Q_MAX) < 0.95
    n = node_max(sol, "load_factor_axial")
    assert n <= N_MAX * (1 + ON_LIMIT)
    assert n == pytest.approx(0.3 * 1.6 * 10.0, rel=1e-5)
    assert abs(max_abs_alpha_deg(sol) - 18.0) < 1.0  # peer README: about 18 deg


@pytest.mark.parametrize("name", ["free_hs", "free_radau"])
def test_ascent200_loss_budget_closes(name, request):
    """The loss quadrature uses the transcription's own weights, so ideal - losses = achieved
    to the defect tolerance (measured |closure| < 1e-6 m/s)."""
    losses = request.getfixturevalue(name).losses
    assert abs(losses.closure_error) < 1e-4
    # all 108 t of propellant at Isp 300 s: ideal delta-V = c ln(10) = 6774.4 m/s
    assert losses.ideal == pytest.approx(300 * 9.807 * math.log(10.0), rel=1e-5)


def test_hermite_simpson_reflight_burns_the_collocated_propellant(free_hs):
    """m' = -eta mdot with eta linear between mesh points is integrated exactly by Simpson's
    rule, so the re-flight must burn the same propellant. Measured: dm = -0.005 kg."""
    assert abs(free_hs.resim_final_error["m"]) < 0.05


def test_radau_reflight_burns_the_collocated_propellant(free_radau):
    assert abs(free_radau.resim_final_error["m"]) < 0.5


# ---------------------------------------------------------------- 3. rocket equation


def test_rocket_equation_optimum_and_resimulation():
    """HS(32) on the rocket-equation ascent. Measured: V_f error 1.8e-5 m/s (rel. 1.7e-8),
    h_f 1.1e-4 m, t_f 6e-7 s long (IPOPT's bound relaxation of m >= m_f); re-flown V_f
    2.4e-5 m/s, h_f 3.2e-4 m."""
    problem = rocket()
    sol = solve(problem, HermiteSimpson(32))
    v, h, m = rocket_exact(problem)
    assert sol.success
    t_burn = problem.vehicle.stages[0].burn_time(G)
    assert sol.final_time == pytest.approx(t_burn, rel=1e-6)
    assert sol.final["V"] == pytest.approx(v, rel=1e-6)
    assert sol.final["h"] == pytest.approx(h, rel=1e-6)
    assert sol.final["m"] == pytest.approx(m, rel=1e-6)
    traj = sol.resimulation
    assert traj["V"][-1] == pytest.approx(v, rel=1e-6)
    assert traj["h"][-1] == pytest.approx(h, rel=1e-6)


@pytest.mark.parametrize("make, sizes, low, high", [
    (Trapezoidal, (8, 16, 32), 1.8, 2.2),  # N = 4: see test_mesh_with_as_many_nodes_as_states
    (HermiteSimpson, (4, 8, 16), 3.5, 4.5),
    (lambda s: Radau(s, 3), (2, 4, 8), 4.5, 5.5),
])
def test_rocket_equation_convergence_order(make, sizes, low, high):
    """Error of V_f and h_f against the closed form at the solved final time (which removes
    the 1e-8 relative bound relaxation of m_f, common to all meshes). Measured errors in h_f:
    trapezoidal (N = 8, 16, 32) 288, 71.9, 18.0 m (orders 2.00, 2.00); Hermite-Simpson 2.16, 0.139,
    8.75e-3 m (3.96, 3.99); Radau d = 3: 2.50, 8.91e-2, 2.88e-3 m (4.81, 4.95)."""
    problem = rocket()
    errors = {"V": [], "h": []}
    for n in sizes:
        sol = solve(problem, make(n), resimulate=False)
        assert sol.converged
        v, h, _ = rocket_exact(problem, sol.final_time)
        errors["V"].append(abs(sol.final["V"] - v))
        errors["h"].append(abs(sol.final["h"] - h))
    print({k: np.array(e) for k, e in errors.items()})
    for key, e in errors.items():
        assert min(e) > 1e-7 * (1e3 if key == "h" else 1.0)  # above the NLP tolerance
        p = np.log2(np.array(e[:-1]) / np.array(e[1:]))
        assert np.all((p > low) & (p < high)), (key, p)


@pytest.mark.parametrize("method", [Trapezoidal(4), HermiteSimpson(2), Radau(1, 4)],
                         ids=repr)
def test_mesh_with_as_many_nodes_as_states(method):
    """Measured before the regression: Trapezoidal(4) converged in 7 iterations, h_f error
    1158 m (the coarse-mesh value of the order test)."""
    sol = solve(rocket(), method, resimulate=False)
    assert sol.converged
    assert sol.final["m"] == pytest.approx(5e4, rel=1e-6)
    assert sol.final_time == pytest.approx(100.0, rel=1e-6)


# ---------------------------------------------------------------- 4. steering and losses


def test_free_steering_beats_optimal_and_hand_picked_gravity_turns(free_hs, gravity_turn,
                                                                   hand_turn):
    """Measured (HS 60): total loss 1682.6 (free) < 1982.1 (optimal gravity turn, V_po 288.3 m/s,
    delta 10.97 deg) < 1997.0 m/s (hand-picked 300 m/s, 11 deg); final speeds 5101.9, 4802.4,
    4787.5 m/s."""
    sols = {"free": free_hs, "gravity turn": gravity_turn, "hand-picked": hand_turn}
    rows = ["ideal", "gravity", "drag", "steering", "total_loss", "achieved"]
    print("\n" + f"{'m/s':>12}" + "".join(f"{k:>14}" for k in sols))
    for r in rows:
        print(f"{r:>12}" + "".join(f"{s.losses.as_dict()[r]:14.2f}" for s in sols.values()))
    print(f"{'V(tf)':>12}" + "".join(f"{s.final['V']:14.2f}" for s in sols.values()))
    for sol in sols.values():
        assert sol.success
        assert node_max(sol, "dynamic_pressure") <= Q_MAX * (1 + ON_LIMIT)
        assert node_max(sol, "load_factor_axial") <= N_MAX * (1 + ON_LIMIT)
    assert free_hs.losses.total_loss < gravity_turn.losses.total_loss < hand_turn.losses.total_loss
    assert free_hs.final["V"] > gravity_turn.final["V"] > hand_turn.final["V"]
    assert gravity_turn.losses.steering == 0.0  # thrust along the velocity
    assert hand_turn.pitchover_speed == pytest.approx(HAND_PITCHOVER[0])
    assert hand_turn.pitchover_angle == pytest.approx(HAND_PITCHOVER[1])
    assert 1.0 < gravity_turn.pitchover_speed < 300.0


# ---------------------------------------------------------------- 5. active limits


def test_dynamic_pressure_limit_20_kpa_is_active_and_holds_between_nodes(q20):
    """Measured (HS 60): V(tf) 4905.9 m/s, max q 20000.00 Pa, re-flown excess 0.20 %."""
    limit = 20e3
    assert q20.success
    q = node_max(q20, "dynamic_pressure")
    assert limit * (1 - ACTIVE) <= q <= limit * (1 + ON_LIMIT)
    assert q20.resim_max_path_violation < 0.01
    assert float(np.max(q20.resimulation["dynamic_pressure"])) <= limit * 1.01
    assert min_throttle_on_arc(q20, "dynamic_pressure", limit) < 1.0 - 1e-3
    assert q20.final["V"] < ASCENT200_VF  # a tighter limit costs speed


def test_axial_load_factor_limit_3_is_active_and_holds_between_nodes(n3):
    """Measured (HS 60): V(tf) 3430.9 m/s, max n 3.0000000, re-flown excess 0.017 %."""
    assert n3.success
    n = node_max(n3, "load_factor_axial")
    assert n == pytest.approx(3.0, rel=ACTIVE)
    assert n <= 3.0 * (1 + ON_LIMIT)
    assert n3.resim_max_path_violation < 0.01
    assert min_throttle_on_arc(n3, "load_factor_axial", 3.0) < 1.0 - 1e-3
    assert n3.final["V"] < ASCENT200_VF


# ---------------------------------------------------------------- 6. infeasible limits

INFEASIBLE = {
    "q_2kPa": {"max_dynamic_pressure": 2e3},
    # below the throttle floor's n = 0.3 * 1.6 = 0.48 at lift-off the problem is refused at
    # load (tests/test_reachable.py); 0.5 passes that bound but cannot climb
    "n_0.5": {"max_axial_load_factor": 0.5},
}


@pytest.mark.parametrize("case", sorted(INFEASIBLE))
def test_infeasible_limits_are_failure_data(ascent, case):
    """Measured (HS 30): Infeasible_Problem_Detected after 430 (q) and 146 (n) iterations."""
    problem = with_limits(ascent, **INFEASIBLE[case])
    sol = solve(problem, HermiteSimpson(30), continuation="never", resimulate=False)
    print(case, sol.status, sol.iterations, sol.diagnosis)
    assert sol.success is False
    assert sol.status != "Solve_Succeeded"
    assert isinstance(sol.diagnosis, tuple) and sol.diagnosis
    assert all(isinstance(d, str) for d in sol.diagnosis)
    assert any(d.strip() for d in sol.diagnosis)
    assert sol.summary()["success"] is False


def test_raise_on_failure_raises_solve_error_with_the_solution(ascent):
    problem = with_limits(ascent, max_axial_load_factor=0.5)
    with pytest.raises(SolveError) as info:
        solve(problem, HermiteSimpson(30), continuation="never", resimulate=False,
              raise_on_failure=True)
    assert info.value.solution.success is False
    assert info.value.solution.status in str(info.value)


def test_infeasible_solve_with_defaults_returns_failure_data(ascent):
    """Default path: continuation "auto" retries through the gravity turn, and the failed
    iterate is not re-flown (it used to be, and CVODES' CV_BAD_T on the diverging controls
    escaped as RuntimeError). Measured: about 2 s with HS(30)."""
    sol = solve(with_limits(ascent, max_dynamic_pressure=2e3), HermiteSimpson(30))
    assert sol.success is False
    assert sol.status != "Solve_Succeeded"
    assert sol.diagnosis and all(isinstance(d, str) and d for d in sol.diagnosis)


# ---------------------------------------------------------------- 7. costates, Hamiltonian


def hamiltonian_ratio(sol):
    """max |H| over the collocation points / max |lambda_V V'| (H = 0: free final time);
    V' from the model Function at the collocated states and controls."""
    worst = 0.0
    for plan, ph in zip(sol.plan, sol.phases, strict=True):
        model = model_for(sol.problem, plan.stage)
        x = np.vstack([ph.point_states[s.name] for s in model.states])
        u = np.vstack([throttle_at_points(ph),
                       np.interp(ph.point_time, ph.control_time, ph.controls["alpha"])])
        p = stage_parameters(sol.problem, plan.stage, plan.vertical)
        vdot = np.asarray(model.f(t=0.0, x=x, u=u, p=p)["xdot"])[model.index("V")]
        scale = float(np.max(np.abs(ph.costates["V"] * vdot)))
        worst = max(worst, float(np.max(np.abs(ph.hamiltonian))) / scale)
    return worst


def test_costates_match_pontryagin_on_the_rocket_equation():
    """Free throttle (0.3..1) stays at 1 (no drag: burn fast); H = lambda . f = 0 and the
    costates are analytic. Measured, Radau(8, 4): max |H| / (lambda_V V') 8.1e-6,
    lambda_V - 1 < 1.9e-6, lambda_m rel. error 8.1e-6; Radau(4, 4): 1.0e-4, 7.8e-7, 1.0e-4."""
    problem = rocket(min_throttle=0.3)
    st = problem.vehicle.stages[0]
    mdot = st.mass_flow_at(G)
    ratios = []
    for segments in (4, 8):
        sol = solve(problem, Radau(segments, 4), resimulate=False)
        assert sol.converged
        ph = sol.phases[0]
        lam, m = ph.costates, ph.point_states["m"]
        assert np.min(throttle_at_points(ph)) > 1 - 1e-5
        accel = st.thrust_vac / m - G
        h_ratio = float(np.max(np.abs(ph.hamiltonian)) / np.max(np.abs(lam["V"] * accel)))
        ratios.append(h_ratio)
        print(f"Radau({segments}, 4): max|H|/scale {h_ratio:.2e}, "
              f"lambda_V - 1 {np.max(np.abs(lam['V'] - 1)):.2e}, "
              f"lambda_m rel {np.max(np.abs(lam['m'] * mdot / accel - 1)):.2e}")
        tol = 1e-3 if segments == 4 else 1e-4
        assert h_ratio < tol
        np.testing.assert_allclose(lam["V"], 1.0, atol=tol)
        np.testing.assert_allclose(lam["m"], accel / mdot, rtol=tol)
        # lambda_h = 0: its term lambda_h h' = lambda_h V in H is negligible
        assert np.max(np.abs(lam["h"] * ph.point_states["V"])) < tol * np.max(accel)
    assert ratios[1] < ratios[0]  # H -> 0 as the mesh is refined


@pytest.mark.parametrize("name, bound", [("free_radau", 1e-2), ("goddard_radau", 2e-2)])
def test_hamiltonian_nearly_zero_on_constrained_problems(name, bound, request, goddard):
    """Autonomous, free final time: H = 0 along the optimum, on constrained arcs too (the
    multiplier term vanishes there). Measured max |H| / max |lambda_V V'|: ascent200
    Radau(20, 4) 3.1e-3 (H in [-0.14, 0.12], scale 45 m/s^2); Goddard Radau(20, 4) 1.1e-2
    (singular arc)."""
    sol = (request.getfixturevalue(name) if name != "goddard_radau"
           else solve(goddard, Radau(20, 4), resimulate=False))
    assert sol.converged
    ratio = hamiltonian_ratio(sol)
    print(f"{name}: max|H| / scale = {ratio:.2e}")
    assert ratio < bound


def test_costates_only_for_radau(free_hs, free_radau):
    for ph in free_hs.phases:
        assert ph.costates is None and ph.hamiltonian is None
    for ph in free_radau.phases:
        assert set(ph.costates) == {"V", "gamma", "h", "range", "m"}
        assert ph.hamiltonian.shape == ph.point_time.shape
        assert ph.costates["V"][-1] == pytest.approx(1.0, abs=1e-4)  # d V(tf) / d V(tf)


# ---------------------------------------------------------------- 8. warm start


def test_warm_start_from_gravity_turn(ascent, free_hs, gravity_turn):
    """Measured (HS 60): cold 58 iterations, warm from the gravity turn 20, continuation
    "always" 20 (after its gravity-turn solve); objectives agree to 1e-9 relative (earlier
    code versions: 49 / 24 / 24 iterations, 1.4e-7)."""
    warm = solve(ascent, MESH, warm_start=gravity_turn)
    assert warm.success
    assert warm.iterations <= free_hs.iterations
    assert warm.objective == pytest.approx(free_hs.objective, rel=1e-6)
    chained = solve(ascent, MESH, continuation="always")
    assert chained.success
    assert chained.objective == pytest.approx(free_hs.objective, rel=1e-6)
    print(f"iterations: cold {free_hs.iterations}, warm {warm.iterations}, "
          f"continuation {chained.iterations}; objectives {free_hs.objective:.6f}, "
          f"{warm.objective:.6f}, {chained.objective:.6f}")


# ---------------------------------------------------------------- 9. determinism, summary


def test_solving_twice_is_deterministic_and_leaves_inputs_alone(ascent, free_hs):
    from ascent_opt.nlp import optimize

    before = dict(optimize.DEFAULT_IPOPT)
    again = solve(ascent, MESH, ipopt={"tol": 1e-8})
    assert again.objective == free_hs.objective  # bit for bit
    assert again.iterations == free_hs.iterations
    assert optimize.DEFAULT_IPOPT == before
    assert ascent == load_problem("ascent200")


def _goddard_with_thrust(thrust):
    """Goddard with another maximum thrust (a dispersion case), solved on a small mesh."""
    p = load_problem("goddard_cops")
    stage = dataclasses.replace(p.vehicle.stages[0], thrust_vac=thrust)
    p = p.replace(vehicle=dataclasses.replace(p.vehicle, stages=(stage,)))
    return solve(p, Trapezoidal(40))


def test_solves_in_a_process_pool_match_serial_solves():
    """Dispersed problems solved by a 2-worker ProcessPoolExecutor (spawned workers, so
    nothing is shared but pickles) give the serial solutions bit for bit; the Solutions,
    re-flights included, come back through pickle."""
    import concurrent.futures
    import multiprocessing

    thrusts = (3.2, 3.5, 3.8)
    serial = [_goddard_with_thrust(t) for t in thrusts]
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        parallel = list(pool.map(_goddard_with_thrust, thrusts))
    for a, b in zip(serial, parallel, strict=True):
        assert a.success and b.success
        assert b.objective == a.objective and b.iterations == a.iterations
        np.testing.assert_array_equal(b.raw["z"], a.raw["z"])
        assert b.resim_final_error == a.resim_final_error
    heights = [s.objective for s in serial]
    assert heights[0] < heights[1] < heights[2]  # more thrust, higher apogee


def test_summary_keys(free_hs):
    s = free_hs.summary()
    keys = {"success", "status", "iterations", "objective", "final_time", "final_mass",
            "final_altitude", "final_speed", "max_q", "max_q_time", "max_load_factor", "losses",
            "solve_seconds", "resim_final_error", "resim_max_path_violation"}
    assert keys <= set(s)
    assert {"ideal", "gravity", "drag", "steering", "rotation"} <= set(s["losses"])
    assert s["success"] is True and s["status"] == "Solve_Succeeded"
    assert s["final_speed"] == free_hs.final["V"]
    assert s["max_q"] == pytest.approx(Q_MAX, rel=ACTIVE)
    assert 0.0 <= s["max_q_time"] <= s["final_time"]
    assert s["solve_seconds"] > 0
    json.dumps(s)  # plain data


# ---------------------------------------------------------------- 10. CLI


def test_cli_solve_goddard_json(capfd):
    """capfd (file-descriptor level) also catches anything IPOPT or CVODES print from C."""
    code = cli.main(["solve", "goddard_cops", "--method", "trapezoidal", "--nodes", "100",
                     "--json"])
    out = capfd.readouterr().out
    assert code == 0
    doc = json.loads(out)
    assert doc["success"] is True
    assert doc["objective"] == pytest.approx(0.01283, rel=1e-3)  # trapezoidal 100: 0.012832


def test_cli_failed_solve_exits_1_with_json_only(tmp_path, capfd):
    text = (PROBLEMS_DIR / "ascent200.toml").read_text()
    assert "max_dynamic_pressure = 40000.0" in text
    path = tmp_path / "ascent_q2.toml"
    path.write_text(text.replace("max_dynamic_pressure = 40000.0",
                                 "max_dynamic_pressure = 2000.0"))
    code = cli.main(["solve", str(path), "--nodes", "30", "--json"])
    out = capfd.readouterr().out
    assert code == 1
    doc = json.loads(out)  # stdout holds the JSON document and nothing else
    assert doc["success"] is False
    assert doc["status"] != "Solve_Succeeded"
    assert doc["diagnosis"]



def test_progress_reports_every_iteration_and_ends_at_the_optimum(capfd):
    """progress=callable sees IPOPT's iterations 0..n with the objective in problem units;
    progress=True writes them to stderr, never to stdout."""
    seen = []
    sol = solve(load_problem("goddard_cops"), Trapezoidal(60), resimulate=False,
                progress=lambda k, f, inf: seen.append((k, f, inf)))
    assert [k for k, _, _ in seen] == list(range(sol.iterations + 1))
    assert seen[-1][1] == pytest.approx(sol.objective, rel=1e-12)
    assert seen[-1][2] < 1e-6
    solve(load_problem("goddard_cops"), Trapezoidal(30), resimulate=False, progress=True)
    out, err = capfd.readouterr()
    assert out == ""
    assert "ipopt iter    0" in err and "infeasibility" in err


def test_hermite_simpson_with_midpoint_controls_matches_the_opti_peer():
    """The classic separated Hermite-Simpson (free midpoint controls) on 100 intervals is the
    transcription of the peers' hand-written Opti script: same optimum, 5102.38 m/s at
    285.75 s (shared/peers README, casadi-opti N=100)."""
    method = HermiteSimpson(100, midpoint_controls=True)
    assert len(method.control_tau) == 201
    sol = solve(load_problem("ascent200"), method, refine=False)
    assert sol.converged
    assert sol.objective == pytest.approx(5102.38, abs=0.02)
    assert sol.final_time == pytest.approx(285.75, abs=0.02)
    # the throttle chatters node to midpoint on the q arc; re-flown with the parabola
    # through each interval's three values (what Simpson's rule integrated) the miss is
    # 17 kg of 108 t of propellant and 3.5 m/s (linear interpolation: 273 kg, 56 m/s)
    assert abs(sol.resim_final_error["m"]) < 50.0
    assert abs(sol.resim_final_error["V"]) < 10.0


@pytest.mark.parametrize("name", ["ascent200", "two_stage", "delta3"])
def test_columnwise_point_function_equals_the_mapped_one(name):
    """The NLP evaluates the point function as elementwise MX operations on whole rows;
    at random states and controls that is the mapped Function to rounding (flat model
    with wind-free exponential air, US76 + C_D table, round Earth)."""
    from ascent_opt.nlp import points

    problem = load_problem(name)
    model = model_for(problem, 0)
    p = tuple(stage_parameters(problem, 0))
    outputs = ("dynamic_pressure", "load_factor", "load_factor_axial", "q_alpha",
               "gravity_loss_rate")
    fn = points.point_function(model, p, outputs)
    rng = np.random.default_rng(1)
    n = 7
    x = sim_state_sample(problem, model, rng, n)
    u = rng.uniform(0.2, 1.0, (model.nu, n))
    X, U = ca.MX.sym("X", model.nx, n), ca.MX.sym("U", model.nu, n)
    columnwise = ca.Function("c", [X, U], points.columnwise(fn, [X, U]))(x, u)
    mapped = fn.map(n)(x, u)
    assert len(columnwise) == len(mapped) == 1 + len(outputs)
    for a, b in zip(columnwise, mapped, strict=True):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-13, atol=1e-13)


def test_vertical_staged_flight_links_held_states_once():
    """two_stage flown straight up (three vertical phases: burn, coast, burn): gamma and
    range are held in every phase, so the links between phases carry only V, h and m (a
    held-to-held row would be 0 = 0, which IPOPT counts as an equality without a variable
    and stops with Not_Enough_Degrees_Of_Freedom). The optimum re-flies to 0.1 m/s."""
    from ascent_opt import Target

    p = load_problem("two_stage").replace(target=Target())
    sol = solve(p, HermiteSimpson(30), "vertical")
    assert sol.success, sol.status
    assert [ph.vertical for ph in sol.plan] == [True, True, True]
    assert sol.final["gamma"] == pytest.approx(math.pi / 2, abs=1e-15)
    assert sol.final["m"] == pytest.approx(p.vehicle.stages[1].dry_mass + p.vehicle.payload_mass,
                                           rel=1e-6)
    assert abs(sol.resim_final_error["V"]) < 0.1
    assert abs(sol.resim_final_error["h"]) < 10.0


def test_iteration_count_is_zero_when_ipopt_stops_before_iterating():
    """An overconstrained NLP (two equalities, one variable): IPOPT returns
    Not_Enough_Degrees_Of_Freedom at once and CasADi leaves iter_count unset."""
    from ascent_opt.nlp.optimize import iteration_count

    x = ca.SX.sym("x")
    nlp = {"x": x, "f": x**2, "g": ca.vertcat(x - 1, x - 2)}
    solver = ca.nlpsol("over", "ipopt", nlp, {"print_time": False, "error_on_fail": False,
                                              "ipopt": {"print_level": 0, "sb": "yes"}})
    solver(lbg=0, ubg=0)
    stats = solver.stats()
    assert stats["return_status"] == "Not_Enough_Degrees_Of_Freedom"
    assert iteration_count(stats, 3000) == 0
    assert iteration_count({"iter_count": 17}, 3000) == 17


def test_thrust_direction_renormalization_is_finite_at_zero():
    """The round model's thrust direction is renormalized at the points; a zero iterate
    gives a finite value and finite derivatives (no raw sqrt of zero), and a unit vector
    comes back unchanged to 1e-12."""
    from ascent_opt.simulation.simulate import model_for

    u = ca.MX.sym("u", 4, 2)
    out = model_for(load_problem("delta3")).unit_controls(u)
    f = ca.Function("f", [u], [out, ca.jacobian(out, u)])
    value, jac = (np.asarray(a) for a in f(np.zeros((4, 2))))
    assert np.all(np.isfinite(value)) and np.all(np.isfinite(jac))
    unit = np.array([[0.7, 0.2], [0.6, 0.0], [0.0, 0.8], [0.8, 0.6]])
    np.testing.assert_allclose(np.asarray(f(unit)[0]), unit, atol=1e-12)


def sim_state_sample(problem, model, rng, n):
    """n random but physical states of ``model``: speeds, altitudes, masses in range."""
    if model.kind == "flat":  # V, gamma, h, range, m
        return np.vstack([rng.uniform(10, 3000, n), rng.uniform(0.1, 1.5, n),
                          rng.uniform(0, 80e3, n), rng.uniform(0, 1e5, n),
                          rng.uniform(0.5, 1.0, n) * problem.vehicle.liftoff_mass])
    r = problem.earth.radius + rng.uniform(0, 80e3, n)
    return np.vstack([r, rng.uniform(-1e5, 1e5, (2, n)), rng.uniform(-3e3, 3e3, (3, n)),
                      rng.uniform(0.5, 1.0, n) * problem.vehicle.liftoff_mass])


def test_vertical_phase_holds_gamma_and_range_as_constants():
    """A vertical phase collocates (V, h, m) only: gamma and range are constants of the
    phase, not decision variables, yet the solution reports all five states."""
    from ascent_opt.nlp import optimize

    goddard = load_problem("goddard_cops")
    n = 50
    built = optimize.build(goddard, Trapezoidal(n))[0]
    assert built.nlp["x"].numel() == 4 * (n + 1) + 1  # V, h, m, throttle per node; T
    assert built.nlp["g"].numel() == 3 * n + 3 + 1  # defects, initial state, end mass
    sol = solve(goddard, Trapezoidal(n), resimulate=False)
    states = sol.phases[0].states
    assert set(states) == {"V", "gamma", "h", "range", "m"}
    assert np.all(states["gamma"] == pytest.approx(math.pi / 2, abs=1e-15))
    assert np.all(states["range"] == 0.0)


def test_shadow_prices_of_the_active_limits_match_finite_differences():
    """ascent200 on HermiteSimpson(60): d V(tf) / d q_max from IPOPT's multipliers against a
    central difference of two re-solves (+-20 Pa), and ~0 for the inactive axial limit."""
    import dataclasses as dc

    from ascent_opt import HermiteSimpson, load_problem, solve

    problem, mesh, tight = load_problem("ascent200"), HermiteSimpson(60), {"tol": 1e-10}
    base = solve(problem, mesh, refine=False, ipopt=tight)
    q = problem.limits.max_dynamic_pressure
    ends = [solve(problem.replace(limits=dc.replace(problem.limits, max_dynamic_pressure=v)),
                  mesh, refine=False, ipopt=tight).objective for v in (q - 20.0, q + 20.0)]
    assert base.success
    assert base.shadow_prices["max_dynamic_pressure"] == pytest.approx(
        (ends[1] - ends[0]) / 40.0, rel=1e-3)  # about 4 m/s per kPa
    assert abs(base.shadow_prices["max_axial_load_factor"]) < 1e-4  # m/s per g0: inactive


def test_progress_goes_through_logging_where_a_handler_is_given(capfd):
    """progress=True logs at INFO on ascent_opt.progress: a handler given there receives
    the lines (and stderr does not)."""
    import logging

    from ascent_opt.nlp.optimize import PROGRESS_LOGGER

    log = logging.getLogger(PROGRESS_LOGGER)
    saved = (log.handlers[:], log.level, log.propagate)
    records = []

    class Keep(logging.Handler):
        def emit(self, record):
            records.append(record.getMessage())

    log.handlers[:] = [Keep()]
    log.setLevel(logging.INFO)
    try:
        sol = solve(load_problem("goddard_cops"), Trapezoidal(30), resimulate=False,
                    progress=True)
    finally:
        log.handlers[:], log.level, log.propagate = saved
    assert len(records) == sol.iterations + 1 and records[0].startswith("ipopt iter    0")
    assert "ipopt iter" not in capfd.readouterr().err
