# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 04 · Staging
#
# The bundled `two_stage` launcher: 118 t at lift-off (T/W 1.5), a kerosene/LOX-like first
# stage (85 t of propellant, 8 t dry) and a second stage (20 t, 2 t dry), 3 t of payload,
# US76 atmosphere and a C_D(Mach) table, flat Earth. The target: 200 km, level (γ = 0);
# limits q ≤ 60 kPa and n ≤ 7 g₀; objective: maximize the final speed.
#
# A stage burns to depletion, drops its dry mass and the next one lights after a 5 s coast.
# Staging does two things to the budget: the mass drop raises the acceleration at once, and
# the coast costs gravity loss with no thrust.

# %%
# %matplotlib inline
from ascent_opt import HermiteSimpson, load_problem, simulate
from ascent_opt.compare import BEST_GRAVITY_TURN, FREE, compare
from ascent_opt.plotting import dashboard

problem = load_problem("two_stage")
[(s.name, s.propellant_mass, s.dry_mass, s.coast_after) for s in problem.vehicle.stages]

# %% [markdown]
# ## The simulated gravity turn
#
# The problem's own guidance (pitch-over 3.5° at 70 m/s, full throttle): each stage burns out,
# the first drops 8 t and the second lights after the coast.

# %%
flight = simulate(problem)
[(e.name, round(e.time, 2)) for e in flight.events]

# %%
dashboard(flight, labels=["simulated gravity turn"], limits=problem.limits,
          title="two_stage: the problem's gravity turn, simulated")

# %% [markdown]
# It overshoots: 222 km instead of 200 km, and it reaches γ = 0 only at burn-out by luck of
# the chosen kick. The optimizer does better.

# %% [markdown]
# ## Optimal staging trajectories
#
# `compare` solves the free-steering optimum and the best gravity turn, each phase (vertical
# rise, first-stage burn, coast, second-stage burn) its own collocation mesh, linked by the
# staging mass drop.
#
# One input matters for free steering: the vertical rise. Left free (the problem allows a
# pitch-over from 1 m/s), the point-mass optimum tips over within two seconds of lift-off,
# because γ' = (T sin α)/(m V) is huge at a few m/s; no vehicle can do that next to its tower.
# We require the vertical rise to reach 50 m/s first, for both candidates.

# %%
cleared = problem.replace(pitchover_speed_bounds=(50.0, 300.0))
result = compare(cleared, method=HermiteSimpson(30))
print(result.table())

# %%
dashboard(result, losses=True, title="two_stage: free steering vs best gravity turn")

# %% [markdown]
# Free steering rides q = 60 kPa from t ≈ 60 s to 85 s; its re-flight (lines) follows its
# nodes (markers) closely. The best
# gravity turn cannot both reach γ = 0 at 200 km and burn all its propellant (thrust along
# the velocity would keep it climbing), so the optimizer cuts the second stage early and
# carries unburnt propellant to the target: its final mass is above the 5 t of dry mass and
# payload, and its ideal ΔV is lower. Free steering burns everything.

# %%
free, best = result[FREE], result[BEST_GRAVITY_TURN]
left = problem.vehicle.stages[-1].dry_mass + problem.vehicle.payload_mass
{"free steering: unburnt propellant [kg]": round(free.final_mass - left, 1) + 0.0,
 "best gravity turn: unburnt propellant [kg]": round(best.final_mass - left, 1) + 0.0}

# %% [markdown]
# *Coming next*: an orbital ascent of the Delta III on the round, rotating Earth (the yapss /
# Betts reference problem) will be added here when the round-Earth optimizer lands.

# %% [markdown]
# ## Headline numbers

# %%
t_stage = flight.event_time("staging")
coast = flight.phase_names.index("coast")  # the boundary sample appears in both phases
mass_jump = float(flight["m"][flight.phase == coast - 1][-1] - flight["m"][flight.phase == coast][0])
assert abs(mass_jump - problem.vehicle.stages[0].dry_mass) < 1e-6 * problem.vehicle.liftoff_mass
assert result.success
assert free.final_speed > best.final_speed
assert abs(free.final_mass - left) < 1.0  # free steering burns everything
assert best.final_mass - left > 100.0  # the gravity turn cannot
assert free.losses["total_loss"] < best.losses["total_loss"]
print(f"staging at {t_stage:.1f} s drops {mass_jump:.0f} kg; free steering "
      f"{free.final_speed:.1f} m/s vs best gravity turn {best.final_speed:.1f} m/s")
