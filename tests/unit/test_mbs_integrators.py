"""Integrators of dembody.mbs.integrators (thesis Eq. 80-85): orders of convergence, adaptive error
control, carried step size, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dembody.mbs.integrators import IntegrationError, IntegratorBDF, IntegratorRK23, IntegratorRK45, make_integrator


def oscillator(t, y):
    """Harmonic oscillator y'' = -y, exact y = cos t."""
    return np.array([y[1], -y[0]])


def error_at_1s(method: str, h: float) -> float:
    integ = make_integrator(method, step=h)
    y = integ.advance(oscillator, 0.0, np.array([1.0, 0.0]), 1.0)
    return float(np.hypot(y[0] - math.cos(1.0), y[1] + math.sin(1.0)))


@pytest.mark.parametrize("method, order", [("euler", 1), ("heun", 2), ("rk4", 4), ("implicit_euler", 1)])
def test_fixed_step_order_of_convergence(method, order):
    """Halving h divides the global error at t = 1 s by 2^order (Eq. 80, 81, 82-84, RK4);
    observed order within 0.1."""
    e1, e2 = error_at_1s(method, 0.01), error_at_1s(method, 0.005)
    assert math.log2(e1 / e2) == pytest.approx(order, abs=0.1)


def test_fixed_step_splits_the_interval_into_equal_substeps():
    """dt = 1e-3 with step 3e-4 gives 4 equal sub-steps (4 evaluations of Euler)."""
    integ = make_integrator("euler", step=3e-4)
    seen = []
    integ.advance(lambda t, y: seen.append(t) or np.zeros(1), 0.0, np.zeros(1), 1e-3)
    assert seen == pytest.approx([0.0, 2.5e-4, 5e-4, 7.5e-4], abs=1e-18)


@pytest.mark.parametrize("cls", [IntegratorRK23, IntegratorRK45, IntegratorBDF])
def test_adaptive_methods_meet_their_tolerance(cls):
    """y' = -2 y over 2 s: the error stays below 100 rtol (local control, global accumulation)."""
    integ = cls(rtol=1e-7, atol=1e-12)
    y = np.array([1.0])
    for k in range(20):
        y = integ.advance(lambda t, y: -2.0 * y, k * 0.1, y, 0.1)
    assert abs(y[0] - math.exp(-4.0)) / math.exp(-4.0) < 100 * 1e-7


def test_rk45_carries_its_step_size_between_intervals():
    """The second interval starts with the step of the first, so it needs fewer evaluations."""
    integ = IntegratorRK45(rtol=1e-8, atol=1e-12)
    y = integ.advance(oscillator, 0.0, np.array([1.0, 0.0]), 0.5)
    n1 = integ.evaluations
    integ.advance(oscillator, 0.5, y, 0.5)
    assert integ.evaluations - n1 < n1
    integ.reset()
    assert integ.step_size is None


def test_rk45_reports_step_size_underflow():
    """A right-hand side that returns nan can never meet the tolerance: IntegrationError, not a hang."""
    integ = IntegratorRK45()
    with pytest.raises(IntegrationError, match="underflow"):
        integ.advance(lambda t, y: np.full_like(y, np.nan), 0.0, np.ones(2), 1.0)


def test_make_integrator_names_the_allowed_methods():
    with pytest.raises(ValueError, match="allowed: euler, heun, rk4, implicit_euler, rk23, rk45, bdf"):
        make_integrator("ode45")
    with pytest.raises(ValueError, match="fixed-step"):
        make_integrator("rk4", rtol=1e-6)
    with pytest.raises(ValueError, match="adaptive"):
        make_integrator("rk45", step=1e-3)
    with pytest.raises(ValueError, match="positive"):
        make_integrator("euler", step=0.0)
