"""Fused integration in the load kernels (issue 7) gives the same numbers as the separate kicks; the
load-balanced mesh loop gives the same numbers for any thread count."""

import warnings
from pathlib import Path

import numba
import numpy as np

from dembody.engine import kernels, simulation
from dembody.engine.balance import spread_stride
from dembody.io.build import build_simulation
from dembody.io.case import load_case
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


def test_spread_stride_permutes_the_blocks():
    """k -> (k * stride) mod n is a permutation for every block count, and it spreads a cluster of
    consecutive blocks (particles near a mesh) over both halves of the k range (both threads)."""
    for n_blocks in list(range(1, 300)) + [1024, 1250, 6561]:
        stride = spread_stride(n_blocks)
        order = (np.arange(n_blocks) * stride) % n_blocks
        assert np.array_equal(np.sort(order), np.arange(n_blocks)), n_blocks
    n_blocks = 1250
    where = np.argsort((np.arange(n_blocks) * spread_stride(n_blocks)) % n_blocks)  # k of each block
    cluster = where[600:640]
    assert 10 <= np.sum(cluster < n_blocks // 2) <= 30


def test_drum_case_same_result_for_one_and_two_threads(tmp_path, monkeypatch):
    """The mesh kernel's strided blocks (engine/balance.py) keep each particle's loads in a fixed
    order: a turning drum mesh gives the same bits with 1 and 2 threads."""
    monkeypatch.setattr(simulation, "SERIAL_BELOW", 0)   # keep both threads for 2,500 particles
    text = (Path(__file__).parents[2] / "cases" / "rotating_drum.yaml").read_text()
    case_file = tmp_path / "drum.yaml"
    case_file.write_text(text.replace("start: 0.3", "start: 0.0"))
    runs = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sim = build_simulation(load_case(case_file))
            sim.step(int(round(0.1 / sim.dt)))   # 0.1 s: the grains land on the drum and it turns
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        runs.append(sim)
    a, b = runs
    assert int(a.state.mesh_contacts.sum()) > 20   # the drum is touched: a real comparison
    for name in ("position", "velocity", "angular_velocity"):
        assert np.array_equal(getattr(a.particles, name), getattr(b.particles, name)), name
    assert np.array_equal(a.bodies[0].torque, b.bodies[0].torque)


def test_pair_block_rows_give_a_power_of_two_count_of_blocks():
    """`neighbours.pair_block_rows`: one block below 1,024 rows, else 2, 4, 8, ... blocks (equal shares
    for 2, 4, ... threads) of at least PAIR_BLOCK_TARGET / 2 rows each that cover all n rows."""
    from dembody.engine.neighbours import PAIR_BLOCK_TARGET, pair_block_rows
    for n in list(range(1, 3000, 7)) + [20_000, 17_394, 100_000, 1_000_000]:
        rows = pair_block_rows(n)
        blocks = -(-n // rows)
        if n < 1024:
            assert blocks == 1, n
        else:
            assert blocks >= 2 and blocks & (blocks - 1) == 0, (n, blocks)
            assert rows >= 512 and (blocks == 2 or rows >= PAIR_BLOCK_TARGET), (n, rows)
        assert (blocks - 1) * rows < n <= blocks * rows, n


def _stirred_box(steps):
    """The regression snapshot's case (400 grown spheres in a closed box with a turning paddle: many
    contacts from the start) after `steps` steps."""
    from tests.verification.test_regression_snapshot import build_case
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = build_case()
    sim.step(steps)
    return sim


def test_pair_blocks_give_the_loads_of_the_reverse_index_path(monkeypatch):
    """Pairs inside a block add the partner's loads directly, pairs across blocks go through the
    reverse index; with blocks of 40 rows (many pairs across) the loads equal those of the path that
    sends every pair through the reverse index (keep_pair_forces), to round-off (the sums run in
    another order)."""
    monkeypatch.setattr(simulation.neighbours, "pair_block_rows", lambda n: 40)
    state = _stirred_box(20).state_dict()
    loads = []
    for keep in (False, True):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            from tests.verification.test_regression_snapshot import build_case
            sim = build_case()
        sim.keep_pair_forces = keep
        sim.load_state_dict(state)
        sim.compute_forces()
        assert sim.state.pair_block_rows == (1 if keep else 40)
        loads.append((sim.particles.force.copy(), sim.particles.torque.copy(), sim.pair_contact_count()))
    (f_blocks, t_blocks, contacts), (f_all, t_all, contacts_all) = loads
    assert contacts == contacts_all > 100   # many contacts: a real comparison
    assert int(np.sum(sim.state.rev_slot >= 0)) == len(sim.state.partners)   # the keep path: all through the index
    np.testing.assert_allclose(f_blocks, f_all, rtol=0, atol=1e-12 * np.abs(f_all).max())
    np.testing.assert_allclose(t_blocks, t_all, rtol=0, atol=1e-12 * np.abs(t_all).max())


def test_pair_blocks_same_bits_for_one_and_two_threads(monkeypatch):
    """Each block runs in row order on one thread and the block sizes do not depend on the thread
    count: the stirred box with blocks of 40 rows steps to the same bits on 1 and 2 threads."""
    monkeypatch.setattr(simulation, "SERIAL_BELOW", 0)
    monkeypatch.setattr(simulation.neighbours, "pair_block_rows", lambda n: 40)
    runs = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        try:
            runs.append(_stirred_box(150))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    a, b = runs
    assert a.pair_contact_count() > 100 and int(np.sum(a.state.rev_slot >= 0)) > 100   # pairs across blocks
    for name in ("position", "velocity", "angular_velocity", "force", "torque"):
        assert np.array_equal(getattr(a.particles, name), getattr(b.particles, name)), name
