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
# # 05 · Explore the gravity turn
#
# Move the sliders and watch the `ascent200` vehicle fly its gravity turn (full throttle,
# open loop, simulated by CVODES in a few milliseconds): the pitch-over speed and kick angle,
# the lift-off thrust-to-weight ratio and the dynamic-pressure limit drawn on the q panel.
#
# Things to try: a low, early pitch-over dives into the ground; a later or gentler one climbs
# too steeply; more T/W climbs faster but meets denser air at high speed and blows through
# q_max. Notebook 03 lets the optimizer make these choices instead.
#
# The sliders need a live kernel; run headless (as the tests do) the notebook builds them
# and calls `update` once, directly, with their initial values.

# %%
# %matplotlib inline
from dataclasses import replace

import ipywidgets as widgets
from IPython.display import display

from ascent_opt import Guidance, load_problem, simulate
from ascent_opt.plotting import dashboard

base = load_problem("ascent200")


def fly(pitchover_speed, pitchover_angle, thrust_to_weight, max_q_kpa):
    """``ascent200`` with the chosen pitch-over, lift-off T/W and q limit, flown open loop."""
    stage = base.vehicle.stages[0]
    thrust = thrust_to_weight * base.vehicle.liftoff_mass * base.earth.g0
    problem = base.replace(
        vehicle=replace(base.vehicle, stages=(replace(stage, thrust_vac=thrust),)),
        guidance=Guidance(pitchover_speed=pitchover_speed, pitchover_angle=pitchover_angle),
        limits=replace(base.limits, max_dynamic_pressure=max_q_kpa * 1e3),
    )
    return problem, simulate(problem)


# %%
sliders = {
    "pitchover_speed": widgets.FloatSlider(value=200.0, min=10.0, max=300.0, step=5.0,
                                           description="V_po [m/s]"),
    "pitchover_angle": widgets.FloatSlider(value=10.0, min=0.5, max=20.0, step=0.25,
                                           description="kick [deg]"),
    "thrust_to_weight": widgets.FloatSlider(value=1.6, min=1.2, max=3.0, step=0.05,
                                            description="T/W [-]"),
    "max_q_kpa": widgets.FloatSlider(value=40.0, min=10.0, max=100.0, step=2.5,
                                     description="q_max [kPa]"),
}
out = widgets.Output()


def update(pitchover_speed, pitchover_angle, thrust_to_weight, max_q_kpa, target=None):
    """Fly the chosen gravity turn and draw its dashboard, inline or into the ``target``
    Output widget (the sliders' panel); return the flight's summary."""
    problem, flight = fly(pitchover_speed, pitchover_angle, thrust_to_weight, max_q_kpa)
    s = flight.summary()
    q_max = problem.limits.max_dynamic_pressure
    verdict = ("within q_max" if s["max_q"] <= q_max
               else f"EXCEEDS q_max by {(s['max_q'] - q_max) / 1e3:.1f} kPa")
    fig = dashboard(flight, labels=[f"V_po {pitchover_speed:g} m/s, kick {pitchover_angle:g}°, "
                                    f"T/W {thrust_to_weight:g}"],
                    limits=problem.limits, title=f"ascent200 gravity turn: {flight.message}")
    text = (f"{flight.message} at t = {s['final_time']:.1f} s: h = {s['final_altitude'] / 1e3:.1f} km, "
            f"V = {s['final_speed']:.0f} m/s, gamma = {s['final_flight_path_angle'] * 57.29578:.1f} deg; "
            f"max q {s['max_q'] / 1e3:.1f} kPa ({verdict}), max n {s['max_load_factor']:.1f} g0; "
            f"losses {s['losses']['total_loss']:.0f} m/s")
    if target is None:
        display(fig)
        print(text)
    else:
        with target:
            target.clear_output(wait=True)
            display(fig)
            print(text)
    return s


def on_change(_change):
    update(**{name: w.value for name, w in sliders.items()}, target=out)


for w in sliders.values():
    w.observe(on_change, names="value")
names = list(sliders)
display(widgets.VBox([widgets.HBox([sliders[n] for n in names[:2]]),
                      widgets.HBox([sliders[n] for n in names[2:]]), out]))

# %% [markdown]
# The initial setting, drawn here; moving a slider redraws the panel under the sliders.

# %%
summary = update(**{name: w.value for name, w in sliders.items()})

# %% [markdown]
# ## Headline numbers
#
# At the initial settings the turn stays under 40 kPa and climbs past 150 km; the same turn
# with T/W = 2 exceeds the limit (more thrust, faster through the dense air).

# %%
_, hot = fly(200.0, 10.0, 2.0, 40.0)
assert summary["max_q"] < 40e3 and summary["final_altitude"] > 150e3
assert hot.summary()["max_q"] > 40e3 > summary["max_q"]
print(f"max q {summary['max_q'] / 1e3:.1f} kPa at T/W 1.6, {hot.summary()['max_q'] / 1e3:.1f} kPa at T/W 2")
