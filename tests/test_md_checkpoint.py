"""Checkpoint then resume equals an uninterrupted run, bit for bit; clean stop on interrupt."""

import os
import signal

import numpy as np
import pytest

from contactopt.errors import FormatError
from contactopt.md.protocols import BiaxialCompression, generate
from contactopt.md.simulation import run
from contactopt.md.state import load_checkpoint, save_checkpoint

FIELDS = ("x", "v", "w", "force", "torque", "xi", "pairs", "wall_s", "wall_v", "wall_xi", "fn", "ft")


def small(integrator="verlet", kernel="auto"):
    st = BiaxialCompression(n=40).initial_state(seed=3, kernel=kernel, integrator=integrator)
    st.v[:] = np.random.default_rng(0).normal(0.0, 0.5, st.v.shape)  # a shaken packing: collisions at once
    if st.gear_x is not None:
        st.gear_x[1] = st.dt * st.v
    return st


def assert_same(a, b):
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.time == b.time and a.step == b.step and a.le_offset == b.le_offset


@pytest.mark.parametrize("integrator", ["verlet", "gear"])
def test_resume_is_bit_identical(tmp_path, integrator):
    ref = small(integrator)
    run(ref, 3000, progress_every=0)
    assert ref.n_rebuilds > 1  # the Verlet list was rebuilt on the way, history carried over
    assert np.count_nonzero(ref.overlap > 0) > 0
    part = small(integrator)
    run(part, 1300, progress_every=0)
    path = save_checkpoint(part, tmp_path / "ck.npz")
    resumed = load_checkpoint(path)
    run(resumed, 1700, progress_every=0)
    assert_same(ref, resumed)


def test_protocol_interrupt_and_resume(tmp_path):
    proto = BiaxialCompression(n=30, max_compress_steps=6000, max_relax_steps=4000)
    ref = generate(proto, seed=5, progress_every=0)
    ck = tmp_path / "run.npz"

    def interrupt(progress):
        if progress.step == 3000:
            os.kill(os.getpid(), signal.SIGINT)  # a Ctrl-C in the middle of a phase

    first = generate(proto, seed=5, checkpoint=ck, callback=interrupt, progress_every=1000)
    assert first.status == "interrupted"
    assert first.state.step == 3000
    assert load_checkpoint(ck).step == 3000
    again = generate(proto, seed=5, checkpoint=ck, resume=True, progress_every=0)
    assert again.status == ref.status
    assert_same(ref.state, again.state)
    assert np.array_equal(ref.network.forces, again.network.forces)


def test_bad_checkpoint(tmp_path):
    bad = tmp_path / "x.npz"
    np.savez(bad, a=np.zeros(3))
    with pytest.raises(FormatError, match="no 'header' entry"):
        load_checkpoint(bad)


def test_resume_with_other_parameters_is_refused(tmp_path):
    from contactopt.errors import OptionError

    ck = tmp_path / "a.npz"
    generate(BiaxialCompression(n=20, max_compress_steps=200, max_relax_steps=0), seed=1, checkpoint=ck,
             progress_every=0)
    with pytest.raises(OptionError, match="with other parameters"):
        generate(BiaxialCompression(n=20, mu_pp=0.1), seed=1, checkpoint=ck, resume=True)
