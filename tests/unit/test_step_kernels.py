"""Fused integration in the load kernels (issue 7) gives the same numbers as the separate kicks."""

import numpy as np

from dembody.engine import kernels
from dembody.studies.settled_bed import build_settling_bed


def test_finish_kick_drift_equals_kick_then_kick_drift(rng):
    """finish_step(FINISH_KICK_DRIFT) is bit for bit kick followed by kick_drift (same loads)."""
    n = 257
    x, v, w = rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    f, t = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    m, inertia = rng.uniform(1e-4, 1e-3, n), rng.uniform(1e-10, 1e-9, n)
    x_ref = x + 1e-3 * rng.normal(size=(n, 3))
    dt = 5e-5
    a = [x.copy(), v.copy(), w.copy()]
    d_a = np.zeros(n)
    kernels.kick(a[1], a[2], f, t, m, inertia, dt)
    kernels.kick_drift(a[0], a[1], a[2], f, t, m, inertia, dt, x_ref, d_a)
    b = [x.copy(), v.copy(), w.copy()]
    d_b = np.zeros(n)
    kernels.finish_step(b[0], b[1], b[2], f, t, m, inertia, dt, kernels.FINISH_KICK_DRIFT, x_ref, d_b)
    for got, want in zip(b + [d_b], a + [d_a]):
        assert np.array_equal(got, want)
    c = [x.copy(), v.copy(), w.copy()]
    kernels.finish_step(c[0], c[1], c[2], f, t, m, inertia, dt, kernels.FINISH_KICK, x_ref, np.zeros(n))
    kernels.kick(v, w, f, t, m, inertia, dt)
    assert np.array_equal(c[0], x) and np.array_equal(c[1], v) and np.array_equal(c[2], w)


def test_many_steps_in_one_call_equal_single_steps():
    """step(k) (drift fused into the previous step's load kernel) ends where k calls of step(1) do."""
    a = build_settling_bed(count=300, seed=4)
    b = build_settling_bed(count=300, seed=4)
    a.step(40)
    for _ in range(40):
        b.step(1)
    for name in ("position", "velocity", "angular_velocity", "force", "torque"):
        assert np.array_equal(getattr(a.particles, name), getattr(b.particles, name)), name
    assert a.rebuilds == b.rebuilds
