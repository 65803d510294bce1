"""A batch of frames (``samplers.Frames``, the stacked arrays the run computes once) gives every
vectorised sampler the result of feeding the same samples one by one, to the bit."""
from types import SimpleNamespace

import numpy as np
import pytest

from sheardiff.samplers import Frame, Frames, KineticStress, Profiles, VelocityPDF, batch_of

L, N = 10.0, 300


def _frames(n, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        x = rng.uniform(0.0, L, (N, 3))
        C = rng.normal(0.0, 1.0, (N, 3))
        C[:, 0] += 0.3 * (x[:, 1] - L / 2)
        out.append(Frame(time=0.1 * k, C=C, disp=np.zeros((N, 3)), n_collisions=k, virial=np.zeros((3, 3)),
                         energy_loss=0.0, x=x))
    return out


def _ctx():
    return SimpleNamespace(params=SimpleNamespace(L=L, shear_rate=1.0, N=N, T0=1.0))


def _as_batch(frames):
    C = np.stack([f.C for f in frames])
    x2 = np.stack([f.x[:, 1] for f in frames])
    return Frames([Frame(time=f.time, C=C[k], disp=f.disp, n_collisions=f.n_collisions, virial=f.virial,
                         energy_loss=f.energy_loss, x=f.x) for k, f in enumerate(frames)], C=C, x2=x2)


@pytest.mark.parametrize("make", [KineticStress, VelocityPDF, Profiles])
def test_a_batch_of_frames_gives_the_result_of_single_samples(make):
    frames = _frames(70)
    ctx = _ctx()
    one, batched = make(), make()
    one.start(frames[0], ctx)
    for f in frames[1:]:
        one.sample(f)
    batched.start(frames[0], ctx)
    for lo in range(1, 70, 23):  # uneven batches, as the run's kernel calls give them
        batched.sample_batch(_as_batch(frames[lo:lo + 23]))
    a, b = one.finish(frames[-1], ctx, {}), batched.finish(frames[-1], ctx, {})
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(np.asarray(a[key]), np.asarray(b[key]), err_msg=key)


def test_batch_of_stacks_plain_frames_as_a_batch_holds_them():
    frames = _frames(4, seed=1)
    batch = _as_batch(frames)
    for name in ("C", "x2"):
        np.testing.assert_array_equal(batch_of(frames, name), batch_of(batch, name))
    assert batch_of(batch, "C") is batch.C
    with pytest.raises(ValueError, match="positions"):
        batch_of([Frame(time=0.0, C=np.zeros((2, 3)), disp=np.zeros((2, 3)), n_collisions=0,
                        virial=np.zeros((3, 3)), energy_loss=0.0)], "x2")


def test_the_profiles_refuse_frames_without_positions():
    frames = [Frame(time=0.0, C=np.zeros((N, 3)), disp=np.zeros((N, 3)), n_collisions=0,
                    virial=np.zeros((3, 3)), energy_loss=0.0) for _ in range(2)]
    prof = Profiles()
    prof.start(_frames(1)[0], _ctx())
    with pytest.raises(ValueError, match=r"positions \(Frame.x\)"):
        prof.sample_batch(frames)
