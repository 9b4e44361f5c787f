"""The numbers of Stengel's lecture reproduced by simulation.

Source: R. F. Stengel, Princeton MAE 342 (Space System Design), "Launch Vehicle Design:
Trajectories and Aerodynamics". Each test states the formulation it flies; the lecture's
flat-earth model is ``V' = (T - D)/m - g sin(gamma)``, ``gamma' = -g cos(gamma)/V`` with
g = 9.807 m/s^2 and rho = 1.225 exp(-h / 9042 m). Run ``pytest -s`` to see the tables.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from ascent_opt.earth import Earth, LaunchSite, launch_site_velocity
from ascent_opt.models.atmosphere import Atmosphere
from ascent_opt.models.binding import model_for, stage_parameters
from ascent_opt.problem import Guidance, Problem
from ascent_opt.simulation.simulate import simulate
from ascent_opt.vehicle import Stage, Vehicle

G = 9.807  # m/s^2, the lecture's g_o
EARTH = Earth(g0=G)  # flat model: constant g = g0 = 9.807
HUGE_ISP = 1e7  # s: mass flow T / (Isp g0) ~ 2e-5 kg/s, so the mass is constant to 1e-5


def lecture_vehicle(thrust_to_weight, drag_coefficient=0.2, area=0.1, mass=100.0,
                    burn_time=400.0):
    """The lecture's vehicle: m = 100 kg, C_D = 0.2, S = 0.1 m^2, thrust = (T/W) m g, mass held
    constant by Isp = 1e7 s, propellant sized to burn for ``burn_time`` (s)."""
    thrust = thrust_to_weight * mass * G
    prop = burn_time * thrust / (HUGE_ISP * G)
    stage = Stage(dry_mass=mass - prop, propellant_mass=prop, thrust_vac=thrust,
                  isp_vac=HUGE_ISP, reference_area=area, drag_coefficient=drag_coefficient)
    return Vehicle((stage,))


# ---------------------------------------------------------------- drag loss, vertical launch

LECTURE_DRAG_LOSS = {2: 336.0, 3: 474.0, 4: 581.0}  # m/s, slide "Typical velocity loss due to drag"


def test_vertical_launch_drag_loss_table():
    """Slide "Typical velocity loss due to drag during launch": vertical launch, constant T/W
    (2, 3, 4), C_D S / m = 0.0002 m^2/kg, final altitude above 80 km -> 336, 474, 581 m/s.

    Assumptions: flat earth, g = 9.807 m/s^2 constant, exponential atmosphere
    rho = 1.225 exp(-h / 9042 m), C_D = 0.2, S = 0.1 m^2, m = 100 kg held constant (Isp 1e7 s),
    no back-pressure, start at rest, stop at 80 km. Tolerance 2 % (the lecture quotes 3
    digits from a plot; we get 333.1 / 471.1 / 577.0 m/s, 0.7-0.9 % low, equal to an
    independent integration, see the next test). "Final altitude
    above 80 km": stopping at 150 km instead changes the loss by < 0.5 %. Also the slide
    "Gravity and drag effects": higher T/W -> more drag loss, less gravity loss.
    """
    rows = {}
    for tw in (2, 3, 4):
        vehicle = lecture_vehicle(tw)
        s = vehicle.stages[0]
        assert s.drag_coefficient * s.reference_area / vehicle.liftoff_mass == pytest.approx(2e-4)
        base = Problem(vehicle=vehicle, earth=EARTH, atmosphere=Atmosphere("exponential"),
                       guidance=Guidance(program="vertical"), stop_altitude=80e3)
        t80 = simulate(base)
        t150 = simulate(base.replace(stop_altitude=150e3))
        for tr, h in ((t80, 80e3), (t150, 150e3)):
            assert tr.message == "reached stop altitude"
            # 1 m, not 1e-3 m: see test_simulate.test_stop_altitude_located (event bug)
            assert tr["altitude"][-1] == pytest.approx(h, abs=1.0)
        rows[tw] = (t80.losses.drag, t150.losses.drag, t80.losses.gravity)

    print("\nT/W  drag loss to 80 km  to 150 km  lecture   gravity loss (m/s)")
    for tw, (d80, d150, grav) in rows.items():
        print(f"{tw:3d}  {d80:17.1f}  {d150:9.1f}  {LECTURE_DRAG_LOSS[tw]:7.0f}   {grav:8.1f}")
    for tw, (d80, d150, _) in rows.items():
        assert d80 == pytest.approx(LECTURE_DRAG_LOSS[tw], rel=0.02)
        assert abs(d150 - d80) < 0.005 * d80
    drags = [rows[tw][0] for tw in (2, 3, 4)]
    gravs = [rows[tw][2] for tw in (2, 3, 4)]
    assert drags[0] < drags[1] < drags[2]
    assert gravs[0] > gravs[1] > gravs[2]


# ---------------------------------------------------------------- gravity and drag example


def _example(drag_coefficient):
    """Slide "Effects of gravity and drag on the velocity vector": T/W = 2, thrust 1960 N,
    C_D = 0.2, S = 0.1 m^2, mass 100 kg; gravity turn after a vertical rise to 50 m/s and a
    2 deg kick; 100 s of flight."""
    vehicle = lecture_vehicle(2.0, drag_coefficient=drag_coefficient, burn_time=100.0)
    assert vehicle.stages[0].thrust_vac == pytest.approx(1960.0, rel=1e-3)
    return Problem(vehicle=vehicle, earth=EARTH, atmosphere=Atmosphere("exponential"),
                   guidance=Guidance(pitchover_speed=50.0, pitchover_angle=2.0))


def test_gravity_and_drag_example():
    """The lecture's T/W = 2 example (see ``_example``): flat earth, g = 9.807, exponential
    atmosphere. After pitch-over gamma falls monotonically (gamma' = -g cos(gamma)/V < 0:
    "strong curvature of the flight path", here 88 -> 26 deg); drag takes hundreds of m/s
    ("significant reduction in velocity magnitude": 387 m/s); the speed stays below the
    same flight with C_D = 0 at every time after lift-off; and the cumulative gravity loss
    equals the trapezoid integral of 9.807 sin(gamma) over the output grid (rel 1e-3).
    """
    with_drag = simulate(_example(0.2))
    no_drag = simulate(_example(0.0))
    for tr in (with_drag, no_drag):
        assert tr.message == "burn-out" and tr.time[-1] == pytest.approx(100.0)
        turn = tr.phase == tr.phase_names.index("gravity_turn")
        gamma = tr["gamma"][turn]
        assert np.all(np.diff(gamma) < 0)
        assert math.degrees(gamma[0]) == pytest.approx(88.0, abs=1e-9)

    gamma_end = math.degrees(with_drag["gamma"][-1])
    assert 10.0 < gamma_end < 45.0
    assert with_drag.losses.drag > 300.0
    assert no_drag.losses.drag == 0.0
    t = np.linspace(0.5, 100.0, 400)
    assert np.all(with_drag.sample("V", t) < no_drag.sample("V", t))

    g = with_drag["gamma"]
    trapezoid = np.concatenate([[0.0], np.cumsum(0.5 * G * (np.sin(g[1:]) + np.sin(g[:-1]))
                                                 * np.diff(with_drag.time))])
    np.testing.assert_allclose(with_drag["gravity_loss"], trapezoid, rtol=1e-3, atol=1e-3)
    print(f"\nT/W 2 example at 100 s: V = {with_drag['V'][-1]:.1f} m/s "
          f"(C_D = 0: {no_drag['V'][-1]:.1f}), gamma = {gamma_end:.1f} deg, "
          f"h = {with_drag['altitude'][-1] / 1e3:.1f} km, gravity loss "
          f"{with_drag.losses.gravity:.1f}, drag loss {with_drag.losses.drag:.1f} m/s")


# ---------------------------------------------------------------- mass ratio and load factor


@pytest.mark.parametrize(("n_initial", "mass_ratio", "n_final"), [
    (1.3, 2.0, 2.6), (2.0, 2.0, 4.0), (3.0, 2.0, 6.0),
    (1.3, 5.0, 6.5), (2.0, 5.0, 10.0), (3.0, 5.0, 15.0),
])
def test_mass_ratio_sets_final_load_factor(n_initial, mass_ratio, n_final):
    """Slide "Mass-ratio effect on final load factor": constant thrust -> n_final / n_initial =
    m_initial / m_final. Vertical flight, flat earth, g0 = 9.807, no drag (S = 0), no
    back-pressure (constant thrust), m0 = 1000 kg, m_f = m0 / mass ratio, Isp 300 s. The
    trajectory's ``load_factor_axial`` (T - D)/(m g0) at lift-off and at burn-out matches the
    table to rel 1e-6."""
    m0 = 1000.0
    stage = Stage.from_wet_mass(m0, m0 / mass_ratio, thrust_vac=n_initial * m0 * G,
                                isp_vac=300.0)
    problem = Problem(vehicle=Vehicle((stage,)), earth=EARTH,
                      guidance=Guidance(program="vertical"))
    tr = simulate(problem)
    assert tr.message == "burn-out"
    n = tr["load_factor_axial"]
    assert n[0] == pytest.approx(n_initial, rel=1e-6)
    assert n[-1] == pytest.approx(n_final, rel=1e-6)
    assert n[-1] / n[0] == pytest.approx(mass_ratio, rel=1e-6)
    assert tr["m"][-1] == pytest.approx(m0 / mass_ratio, rel=1e-9)


# ---------------------------------------------------------------- launch site


LECTURE_EARTH = Earth(radius=6378e3, rotation_rate=7.29e-5)


def test_launch_site_velocity():
    """Slide "Effect of launch site on launch velocity": Delta V ~ Omega R cos(L) cos(beta),
    beta from East ("up to 465 m/s"). Omega = 7.29e-5 rad/s, R = 6378 km. Our azimuth is from
    North, so the dependence is sin(azimuth); westward is negative. Cape Canaveral, 28.5 deg
    due East: 408.6 m/s."""
    v_eq = launch_site_velocity(0.0, 90.0, LECTURE_EARTH)
    assert v_eq == pytest.approx(465.0, abs=1.0)
    assert v_eq == pytest.approx(7.29e-5 * 6378e3, rel=1e-12)
    for lat in (0.0, 28.5, 45.0, 60.0, 89.0):
        for az in (0.0, 30.0, 90.0, 135.0, 180.0, 270.0):
            expected = v_eq * math.cos(math.radians(lat)) * math.sin(math.radians(az))
            got = launch_site_velocity(lat, az, LECTURE_EARTH)
            assert got == pytest.approx(expected, rel=1e-12, abs=1e-9)
    assert launch_site_velocity(0.0, 270.0, LECTURE_EARTH) == pytest.approx(-v_eq, rel=1e-12)
    assert launch_site_velocity(10.0, 250.0, LECTURE_EARTH) < 0
    assert abs(launch_site_velocity(0.0, 0.0, LECTURE_EARTH)) < 1e-9  # due North: nothing
    cape = launch_site_velocity(28.5, 90.0, LECTURE_EARTH)
    assert cape == pytest.approx(408.0, abs=1.0)
    print(f"\nlaunch-site velocity: equator {v_eq:.1f} m/s, 28.5 deg {cape:.1f} m/s (lecture 465)")


@pytest.mark.parametrize(("latitude", "altitude"), [(0.0, 0.0), (28.5, 0.0), (51.6, 1500.0)])
def test_round_simulation_reports_rotation(latitude, altitude):
    """A round-model flight starting at rest on the pad at latitude L, pad altitude h, has
    inertial speed Omega (R + h) cos(L) at t = 0, reported as ``losses.rotation``. Lecture
    Earth (Omega = 7.29e-5 rad/s, R = 6378 km, mu 3.986e14), small gravity-turn rocket, stop
    at 2 km. Tolerance 2e-3 m/s: the pad air speed is reported as the regularized
    norm sqrt(0 + eps^2) = 1e-3 m/s, which ``rotation`` subtracts."""
    stage = Stage(dry_mass=200.0, propellant_mass=800.0, thrust_vac=2.5e4, isp_vac=280.0,
                  reference_area=0.2, drag_coefficient=0.3)
    site = LaunchSite(latitude=latitude, longitude=-30.0, altitude=altitude, azimuth=90.0)
    problem = Problem(vehicle=Vehicle((stage,)), model="round", earth=LECTURE_EARTH, site=site,
                      stop_altitude=altitude + 2e3)
    tr = simulate(problem)
    expected = 7.29e-5 * (6378e3 + altitude) * math.cos(math.radians(latitude))
    assert tr.losses.rotation == pytest.approx(expected, abs=2e-3)
    assert tr["speed"][0] == pytest.approx(expected, rel=1e-9)
    assert tr.losses.closure_error == pytest.approx(0.0, abs=1e-3)


# ---------------------------------------------------------------- max q, Mach 1, max drag


def _mach_one_altitude(tr):
    mach, h = tr["mach"], tr["altitude"]
    k = int(np.argmax(mach >= 1.0))
    assert k > 0, "never supersonic"
    w = (1.0 - mach[k - 1]) / (mach[k] - mach[k - 1])
    return h[k - 1] + w * (h[k] - h[k - 1])


def _drag_force(problem, tr):
    """Drag (N) along the trajectory, from the model Function (the Trajectory's ``drag``
    series is the cumulative drag *loss*, m/s: see test_simulate)."""
    model = model_for(problem)
    x = np.vstack([tr[s.name] for s in model.states])
    u = np.vstack([tr[s.name] for s in model.controls])
    out = model.f(t=0.0, x=x, u=u, p=stage_parameters(problem, 0))
    return np.asarray(out["drag"]).ravel()


def test_max_q_mach_one_and_max_drag_altitudes():
    """Slides "Typical properties of launch trajectories", T/W = 2 and 4: "maximum dynamic
    pressure, Mach = 1, maximum drag ... tend to occur at similar altitudes".

    Assumptions: the lecture's vehicle (m = 100 kg constant, C_D = 0.2, S = 0.1 m^2, thrust
    1961 / 3923 N), flat earth, g = 9.807, exponential density 1.225 exp(-h / 9042 m) with the
    package's US76 speed of sound for Mach, gravity turn after a vertical rise to 50 m/s and a
    2 deg kick, flown to 100 s or 50 km. What the model gives (checked before asserting):
    T/W 2: max q 8.6 km, Mach 1 7.5 km; T/W 4: max q 7.3 km, Mach 1 2.4 km. With a constant
    C_D, drag = C_D q S, so max drag is at max q exactly. Asserted: the three altitudes are
    within 10 km of each other and below 20 km, and max q comes lower for T/W 4 than for
    T/W 2 (the faster vehicle meets its drag-limited peak q earlier, in denser air).
    """
    found = {}
    for tw in (2, 4):
        problem = Problem(vehicle=lecture_vehicle(tw, burn_time=100.0), earth=EARTH,
                          atmosphere=Atmosphere("exponential"),
                          guidance=Guidance(pitchover_speed=50.0, pitchover_angle=2.0),
                          stop_altitude=50e3)
        tr = simulate(problem)
        _, q_max, h_q = tr.at_max("dynamic_pressure")
        assert 0 < int(np.argmax(tr["dynamic_pressure"])) < len(tr.time) - 1  # interior peak
        drag = _drag_force(problem, tr)
        np.testing.assert_allclose(drag, 0.2 * 0.1 * tr["dynamic_pressure"], rtol=1e-12)
        h_drag = tr["altitude"][int(np.argmax(drag))]
        found[tw] = (h_q, _mach_one_altitude(tr), h_drag, q_max)

    print("\nT/W  max q alt (km)  Mach 1 alt (km)  max drag alt (km)  max q (kPa)")
    for tw, (h_q, h_m, h_d, q) in found.items():
        print(f"{tw:3d}  {h_q / 1e3:14.2f}  {h_m / 1e3:15.2f}  {h_d / 1e3:17.2f}  {q / 1e3:10.1f}")
    for tw, alts in found.items():
        alts = alts[:3]
        assert max(alts) - min(alts) < 10e3, (tw, alts)
        assert max(alts) < 20e3 and min(alts) > 1e3, (tw, alts)
        assert alts[2] == alts[0]  # constant C_D: max drag at max q
    assert found[4][0] < found[2][0]
    assert found[4][1] < found[2][1]  # and Mach 1 comes lower too


# ---------------------------------------------------------------- rocket equation


def test_rocket_equation_and_vertical_burn_closed_form():
    """No drag (S = 0), vacuum (no back-pressure, T = T_vac), flat earth with constant
    g = 9.807, vertical flight from rest, m0 = 10 t, m_f = 2.5 t, Isp 320 s, T = 2.5 m0 g.

    Closed form with c = Isp g0, mdot = (m0 - m_f)/t_b:
    ideal = c ln(m0/m_f) (Tsiolkovsky); V(t) = -c ln(1 - mdot t / m0) - g t, so
    V(t_b) = c ln(m0/m_f) - g t_b; integrating V,
    h(t_b) = c t_b - c m_f t_b ln(m0/m_f) / (m0 - m_f) - g t_b^2 / 2.
    The h formula is first checked against quad() of V(t) (rel 1e-12); the simulation
    must match all three to rel 1e-6.
    """
    m0, mf, isp = 10e3, 2.5e3, 320.0
    c = isp * G
    stage = Stage.from_wet_mass(m0, mf, thrust_vac=2.5 * m0 * G, isp_vac=isp)
    mdot = stage.mass_flow_at(G)
    t_b = stage.burn_time(G)
    ratio = m0 / mf
    v_closed = c * math.log(ratio) - G * t_b
    h_closed = c * t_b - c * mf * t_b * math.log(ratio) / (m0 - mf) - 0.5 * G * t_b**2

    h_quad, err = quad(lambda t: -c * math.log(1.0 - mdot * t / m0) - G * t, 0.0, t_b,
                       epsabs=0, epsrel=1e-13)
    assert h_quad == pytest.approx(h_closed, rel=1e-12)

    tr = simulate(Problem(vehicle=Vehicle((stage,)), earth=EARTH,
                          guidance=Guidance(program="vertical")))
    assert tr.message == "burn-out"
    assert tr.time[-1] == pytest.approx(t_b, rel=1e-12)
    assert tr.losses.ideal == pytest.approx(c * math.log(ratio), rel=1e-6)
    assert tr["V"][-1] == pytest.approx(v_closed, rel=1e-6)
    assert tr["altitude"][-1] == pytest.approx(h_closed, rel=1e-6)
    assert tr.losses.drag == 0.0 and tr.losses.steering == 0.0
    assert tr.losses.gravity == pytest.approx(G * t_b, rel=1e-6)
    print(f"\nrocket equation: ideal {tr.losses.ideal:.6f} vs {c * math.log(ratio):.6f} m/s, "
          f"V(t_b) {tr['V'][-1]:.6f} vs {v_closed:.6f} m/s, "
          f"h(t_b) {tr['altitude'][-1]:.4f} vs {h_closed:.4f} m")


def _reference_drag_loss(thrust_to_weight, stop_altitude=80e3):
    """Independent integration of the same vertical flight (scipy DOP853, rtol 1e-12):
    V' = T/m - D/m - g, h' = V, m' = -T/(Isp g0), drag loss' = D/m."""
    from scipy.integrate import solve_ivp

    thrust = thrust_to_weight * 100.0 * G
    mdot = thrust / (HUGE_ISP * G)

    def rhs(t, y):
        v, h, _, m = y
        d = 0.2 * 0.1 * 0.5 * 1.225 * math.exp(-h / 9042.0) * v * v
        return [(thrust - d) / m - G, v, d / m, -mdot]

    def top(t, y):
        return y[1] - stop_altitude

    top.terminal = True
    sol = solve_ivp(rhs, (0.0, 1e3), [0.0, 0.0, 0.0, 100.0], method="DOP853", rtol=1e-12,
                    atol=1e-12, events=top)
    return sol.y[2, -1]


def test_vertical_drag_loss_matches_reference_integration():
    """The drag-loss table flight (see above) agrees with an independent high-accuracy
    integration of the same equations (333.128 / 471.113 / 576.994 m/s) to rel 1e-6.

    Guards the integrator's state scaling: when ``simulate.state_scale`` scaled speeds by the
    exhaust speed Isp g0 (1e8 m/s here), CVODES' absolute tolerance became ~0.01 m/s and
    ~1e5 m and the loss was off by 6e-4 relative (332.92 m/s at T/W 2)."""
    for tw in (2, 3, 4):
        problem = Problem(vehicle=lecture_vehicle(tw), earth=EARTH,
                          atmosphere=Atmosphere("exponential"),
                          guidance=Guidance(program="vertical"), stop_altitude=80e3)
        assert simulate(problem).losses.drag == pytest.approx(_reference_drag_loss(tw), rel=1e-6)
