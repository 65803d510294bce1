"""In-kernel snapshots: one kernel call serving many sample intervals must see exactly the states
that separate calls return, and the trajectory must not depend on how steps are split into calls."""
import numpy as np
import pytest

from sheardiff.params import SimParams
from sheardiff.sim import engine
from sheardiff.sim.records import new_snapshots


@pytest.fixture(scope="module")
def params():
    return SimParams(St=2.0, phi=0.2, L=10.0, e=0.9, seed=3, collisions_per_particle=10)


def test_trajectory_is_the_same_to_the_bit_however_the_steps_are_split(params):
    s0 = engine.init(params)
    one = engine.advance(s0, params, 24)
    split = s0
    for n in (5, 1, 7, 11):
        split = engine.advance(split, params, n)
    assert one.n_collisions > 30
    assert split.step == one.step == 24 and split.time == one.time == 24 * params.dt
    for name in ("x", "v", "disp", "virial"):
        np.testing.assert_array_equal(getattr(split, name), getattr(one, name))
    assert split.energy_loss == one.energy_loss and split.n_collisions == one.n_collisions


def test_snapshots_equal_the_states_of_separate_calls(params):
    s0 = engine.advance(engine.init(params), params, 3)
    every, K = 4, 5
    snap = new_snapshots(K, params.N, every)
    batched = engine.advance(s0, params, every * K + 2, snapshots=snap)  # 2 steps past the last snapshot
    assert int(snap.n[0]) == K
    ref = s0
    for k in range(K):
        ref = engine.advance(ref, params, every)
        np.testing.assert_array_equal(snap.x[k], ref.x)
        np.testing.assert_array_equal(snap.v[k], ref.v)
        np.testing.assert_array_equal(snap.disp[k], ref.disp)
        np.testing.assert_array_equal(snap.virial[k], ref.virial)
        np.testing.assert_array_equal(snap.collisions[k], ref.collisions)
        assert snap.n_collisions[k] == ref.n_collisions and snap.energy_loss[k] == ref.energy_loss
        assert snap.n_tc_elastic[k] == ref.n_tc_elastic
    ref = engine.advance(ref, params, 2)
    np.testing.assert_array_equal(batched.x, ref.x)
    np.testing.assert_array_equal(batched.v, ref.v)


def test_full_snapshot_buffer_stops_recording_not_the_run(params):
    s0 = engine.init(params)
    snap = new_snapshots(2, params.N, 1)
    out = engine.advance(s0, params, 5, snapshots=snap)
    assert int(snap.n[0]) == 2 and out.step == 5
    with pytest.raises(ValueError, match="particles"):
        engine.advance(out, params, 1, snapshots=new_snapshots(1, params.N + 1, 1))


def test_advance_sampled_returns_the_states_of_repeated_advance_calls(params):
    s0 = engine.advance(engine.init(params), params, 2)
    final, samples = engine.advance_sampled(s0, params, 3, 2)
    ref = s0
    for st in samples:
        ref = engine.advance(ref, params, 2)
        assert (st.step, st.time, st.n_collisions, st.energy_loss) == (ref.step, ref.time, ref.n_collisions,
                                                                       ref.energy_loss)
        np.testing.assert_array_equal(st.peculiar_velocity(1.0), ref.peculiar_velocity(1.0))
        np.testing.assert_array_equal(st.disp, ref.disp)
    np.testing.assert_array_equal(final.x, ref.x)
    assert final.step == samples[-1].step


def test_gather_and_scatter_are_numpys_row_indexing_and_its_inverse():
    rng = np.random.default_rng(4)
    perm = rng.permutation(37).astype(np.int64)
    for src in (rng.normal(size=(37, 3)), rng.integers(0, 9, 37), rng.normal(size=37)):
        np.testing.assert_array_equal(engine._gather(src, perm), src[perm])
        back = np.empty_like(src)
        back[perm] = src
        np.testing.assert_array_equal(engine._scatter(src, perm), back)
        np.testing.assert_array_equal(engine._scatter(engine._gather(src, perm), perm), src)
