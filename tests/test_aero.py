"""Aerodynamic models: the C_D(Mach) table stays within its data and is smooth."""

import casadi as ca
import numpy as np
import pytest

from ascent_opt.models.aero import drag_coefficient_model, dynamic_pressure, mach_number
from ascent_opt.problem import load_problem

TABLES = [
    ((0.0, 0.30), (0.8, 0.35), (1.1, 0.55), (2.0, 0.40), (5.0, 0.30)),  # sharp transonic peak
    ((0.0, 0.30), (0.8, 0.32), (1.05, 0.50), (1.5, 0.42), (3.0, 0.30), (6.0, 0.25)),
    ((0.5, 0.2), (3.0, 0.6)),
]


@pytest.mark.parametrize("table", TABLES)
def test_cd_table_is_shape_preserving(table):
    """Between the rows the curve never leaves [min C_D, max C_D] (a cubic spline through
    the first table dips to -0.87 at Mach 4); at the rows it is within 6 % of the data;
    beyond the ends it holds the end values; it is finite for any Mach."""
    cd = drag_coefficient_model(table)
    machs, values = np.array(table).T
    grid = np.linspace(machs[0] - 5, machs[-1] + 5, 4001)
    got = cd(grid)
    assert got.min() >= values.min() - 1e-3 and got.max() <= values.max() + 1e-3
    np.testing.assert_allclose(cd(machs), values, rtol=0.06)
    assert cd(-1e12) == pytest.approx(values[0], abs=5e-3)
    assert cd(1e12) == pytest.approx(values[-1], abs=5e-3)


def test_cd_table_is_c2_and_symbolic():
    """SX and float evaluation agree; the second derivative exists and is finite everywhere."""
    cd = drag_coefficient_model(TABLES[0])
    m = ca.SX.sym("m")
    f = ca.Function("f", [m], [cd(m), ca.hessian(cd(m), m)[0]])
    for mach in (-1e9, 0.0, 1.1, 3.0, 1e9):
        value, curvature = (float(v) for v in f(mach))
        assert value == pytest.approx(float(cd(mach)), rel=1e-12)
        assert np.isfinite(curvature)


def test_bundled_tables_never_make_drag_negative():
    """Every bundled problem's C_D(Mach) is positive from Mach 0 to 30."""
    from ascent_opt.problem import bundled_problems

    for name in bundled_problems():
        for stage in load_problem(name).vehicle.stages:
            cd = drag_coefficient_model(stage.drag_coefficient)
            assert np.min(cd(np.linspace(0, 30, 3001))) >= 0.0, (name, stage.name)


def test_dynamic_pressure_and_mach():
    assert dynamic_pressure(1.225, 100.0) == pytest.approx(6125.0)
    assert mach_number(340.29, 340.29) == pytest.approx(1.0)
