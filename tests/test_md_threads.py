"""The threaded pair loop (``MDState.threads``): equal to the serial loop to round-off, reproducible bit for bit."""

import copy
import json

import numpy as np
import pytest

from contactopt.errors import OptionError
from contactopt.md.contact_law import ContactLaw
from contactopt.md.forces import evaluate
from contactopt.md.integrators import advance, step
from contactopt.md.kernels import numba_available
from contactopt.md.protocols import BiaxialCompression, generate
from contactopt.md.simulation import new_state
from contactopt.md.state import load_checkpoint, save_checkpoint

needs_numba = pytest.mark.skipif(not numba_available(), reason="numba not installed")
R = 1e-3
FIELDS = ("x", "v", "w", "force", "torque", "xi", "pairs", "fn", "ft", "overlap")


def dense(dim: int, threads: int = 1, seed: int = 0):
    """A periodic jittered lattice of pitch 2R with radii in [0.95, 1.05] R, shaken: overlaps, sliding, spins."""
    rng = np.random.default_rng(seed)
    if dim == 2:
        i, j = np.meshgrid(np.arange(12), np.arange(12), indexing="xy")
        x = np.column_stack([(i + 0.5 * (j % 2)).ravel(), j.ravel() * np.sqrt(3) / 2]) * 2 * R
        box = np.array([12.0, 12 * np.sqrt(3) / 2]) * 2 * R
    else:
        base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
        g = np.array(np.meshgrid(*[np.arange(5)] * 3, indexing="ij")).reshape(3, -1).T
        x = (g[:, None, :] + base[None]).reshape(-1, 3) * 2 * np.sqrt(2) * R
        box = np.full(3, 5 * 2 * np.sqrt(2) * R)
    x = np.mod(x + rng.uniform(-0.02, 0.02, x.shape) * R, box)
    n = x.shape[0]
    return new_state(x, rng.uniform(0.95 * R, 1.05 * R, n), law_pp=ContactLaw("linear", 1e4, e_n=0.2, mu=0.4),
                     velocities=rng.normal(0.0, 0.05, (n, dim)), spins=rng.normal(0.0, 20.0, (n, 1 if dim == 2 else 3)),
                     box=(np.zeros(dim), box), periodic=(True,) * dim, kernel="numba", threads=threads)


@needs_numba
@pytest.mark.parametrize("dim", [2, 3])
def test_one_evaluation_equals_serial_to_round_off(dim):
    st = dense(dim)
    advance(st, 200)  # tangential histories, sliding contacts, spins
    assert np.count_nonzero(st.overlap > 0) > 2 * st.n and np.any(np.abs(st.xi) > 0)
    for threads in (2, 3, 7):
        a, b = copy.deepcopy(st), copy.deepcopy(st)
        b.threads = threads
        evaluate(a)
        evaluate(b)
        for name in ("force", "torque"):  # sums in another order: round-off of the largest value
            ref = getattr(a, name)
            assert np.max(np.abs(getattr(b, name) - ref)) <= 1e-13 * np.max(np.abs(ref)), (threads, name)
        for name in ("fn", "ft", "overlap", "xi"):  # per pair: the same operations
            assert np.array_equal(getattr(a, name), getattr(b, name)), (threads, name)


@needs_numba
def test_runs_at_fixed_threads_are_bit_identical_by_blocks_and_by_steps():
    st = dense(3, threads=2)
    a, b, c = copy.deepcopy(st), copy.deepcopy(st), copy.deepcopy(st)
    advance(a, 400)
    advance(b, 150)
    advance(b, 250)
    for _ in range(400):
        step(c)
    assert a.n_rebuilds > st.n_rebuilds
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert np.array_equal(getattr(a, name), getattr(c, name)), name


@needs_numba
def test_threaded_protocol_gives_the_same_packing_statistics():
    proto = BiaxialCompression(n=120)
    runs = {t: generate(proto, seed=3, threads=t, progress_every=0) for t in (1, 2)}
    assert runs[2].state.threads == 2
    one, two = runs[1], runs[2]
    assert one.status == two.status == "static"
    assert abs(one.check.z - two.check.z) < 0.3
    # the loaded walls set the stress: the mean normal force of both packings agrees to a few per cent
    m1, m2 = one.network.normal_forces.mean(), two.network.normal_forces.mean()
    assert abs(m1 - m2) < 0.05 * m1


@needs_numba
def test_threads_survive_a_checkpoint_and_resume_bit_for_bit(tmp_path):
    st = dense(2, threads=2)
    advance(st, 100)
    path = tmp_path / "s.ckpt"
    save_checkpoint(st, path)
    back = load_checkpoint(path)
    assert back.threads == 2
    advance(st, 200)
    advance(back, 200)
    for name in FIELDS:
        assert np.array_equal(getattr(st, name), getattr(back, name)), name


def test_bad_thread_counts_are_refused():
    with pytest.raises(OptionError, match="threads: expected an integer >= 1, got 0"):
        dense(2, threads=0)
    with pytest.raises(OptionError, match="threads"):
        dense(2, threads=1.5)
    x = np.array([[0.0, 0.0], [3 * R, 0.0]])
    with pytest.raises(OptionError, match="need the compiled kernel; kernel 'numpy'"):
        new_state(x, [R, R], law_pp=ContactLaw("linear", 1e4), kernel="numpy", threads=2)
    with pytest.raises(OptionError, match="cd engine has no threaded loop"):
        generate(BiaxialCompression(n=20), engine="cd", threads=2)


@needs_numba
def test_cli_runs_threads_and_reports_them(tmp_path, capsys):
    from contactopt.cli import main

    out = tmp_path / "b.npz"
    code = main(["generate", "biaxial", "--n", "40", "--threads", "2", "--progress", "0", "--json", "--out", str(out)])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["threads"] == 2 and summary["network"]["n_contacts"] > 0


@needs_numba
def test_parallel_copies_of_shared_loops_are_not_cached():
    # numba keys its cache by source: a cached parallel copy of drift/kick/gravity would take the serial
    # copy's entry, and the next process would run the serial path in threads (measured: 5-100x slower)
    from contactopt.md.kernels import compiled

    for name in ("drift", "kick", "gravity"):
        assert type(compiled(f"{name}_par")._cache).__name__ == "NullCache", name
        assert type(compiled(name)._cache).__name__ != "NullCache", name
