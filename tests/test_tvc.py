"""The thrust-vector budget arithmetic against the lecture's table (NASA TN D-4662):
totals 1.68 / 2.69 / 1.49 deg for Apollo / Voyager / SSOPM, as printed (two decimals)."""

import pytest

from ascent_opt.tvc import LECTURE_BUDGETS, TVCBudget
from ascent_opt.validation import ProblemError


@pytest.mark.parametrize("name, printed", [("Apollo", 1.68), ("Voyager", 2.69),
                                           ("SSOPM", 1.49)])
def test_lecture_totals(name, printed):
    budget = LECTURE_BUDGETS[name]
    assert round(budget.total, 2) == printed
    assert budget.total < budget.steady_winds + budget.gusts + budget.thrust_misalignment \
        + budget.thrust_and_weights  # the random items combine root sum square
    assert budget.rows()[-1] == ("total", budget.total)


def test_pitch_program_is_not_in_the_total():
    a = TVCBudget(1.0, 0.3, 0.4, 0.0, pitch_program=0.0)
    b = TVCBudget(1.0, 0.3, 0.4, 0.0, pitch_program=5.0)
    assert a.total == b.total == pytest.approx(1.5)


def test_negative_deflection_is_refused():
    with pytest.raises(ProblemError, match="tvc.gusts = -0.1 deg: must be zero or positive"):
        TVCBudget(1.0, -0.1, 0.2, 0.1)
