"""Contact dynamics on the MD protocols (``engine="cd"``, integrator ``"moreau_jean"``)."""

from __future__ import annotations

import json
import os
import signal

import numpy as np
import pytest

import contactopt as co
from contactopt.contact.engine import cd_time_step
from contactopt.errors import OptionError
from contactopt.md import ContactLaw
from contactopt.md.boundaries import PlaneWall
from contactopt.md.equilibrium import static_check
from contactopt.md.export import to_network
from contactopt.md.protocols import BiaxialCompression, SimpleShear, generate
from contactopt.md.simulation import new_state, run
from contactopt.md.state import load_checkpoint

G = 9.81


def _column(n: int = 4, mu: float = 0.3) -> co.md.MDState:
    """``n`` equal disks stacked on a floor between two side walls, slightly apart, under gravity."""
    r = 0.01
    x = np.column_stack([np.zeros(n), r + np.arange(n) * 2.02 * r])
    walls = [PlaneWall((0.0, 0.0), (0.0, 1.0), name="y-"), PlaneWall((-0.0105, 0.0), (1.0, 0.0), name="x-"),
             PlaneWall((0.0105, 0.0), (-1.0, 0.0), name="x+")]
    law = ContactLaw("linear", 1e5, 0.2, mu)
    st = new_state(x, np.full(n, r), law_pp=law, law_pw=law, density=1000.0, walls=walls, gravity=(0.0, -G),
                   integrator="moreau_jean", dt=1e-3)
    st.cd_e_n = 0.0
    return st


def test_column_comes_to_rest_carrying_the_weights() -> None:
    st = _column()
    res = run(st, 2000, until=lambda s: static_check(s).met, check_every=10)
    assert res.status == "until"
    net = to_network(st)
    assert net.meta["source"] == "contactopt.cd"
    w = float(st.mass[0]) * G
    floor = (net.pairs[:, 0] >= net.n_particles) & (np.abs(net.normals[:, 1]) > 0.99)
    assert net.forces[floor, 0].sum() == pytest.approx(4 * w, rel=1e-6)
    pp = net.pairs[:, 0] < net.n_particles
    # the contact between disk k and k+1 carries the weight of the disks above it
    top = np.maximum(net.pairs[pp, 0], net.pairs[pp, 1])
    np.testing.assert_allclose(np.sort(net.forces[pp, 0]), np.sort((4 - top) * w), rtol=1e-6)
    assert co.solve_static(net, friction=True).status == "solved"


def test_ctrl_c_checkpoint_resumes_bit_for_bit(tmp_path) -> None:
    a = _column()
    run(a, 60)
    b = _column()
    ck = tmp_path / "cd.npz"

    def ctrl_c(progress) -> None:  # type: ignore[no-untyped-def]
        if progress.step == 25:
            os.kill(os.getpid(), signal.SIGINT)

    first = run(b, 60, callback=ctrl_c, progress_every=5, checkpoint=ck)
    assert first.status == "interrupted" and b.step == 25
    c = load_checkpoint(ck)
    assert c.integrator == "moreau_jean" and c.step == 25 and c.cd_impulse.shape == b.cd_impulse.shape
    run(c, 35)
    for name in ("x", "v", "w", "cd_impulse", "cd_pairs", "fn", "wall_fn", "wall_s"):
        np.testing.assert_array_equal(getattr(a, name), getattr(c, name), err_msg=name)


def test_dumped_step_is_the_solved_problem(tmp_path) -> None:
    st = _column()
    st.meta["cd_dump"] = {"dir": str(tmp_path), "every": 10}
    run(st, 40)
    files = sorted(tmp_path.glob("step_*.hdf5"))
    assert [f.name for f in files] == [f"step_{k:08d}.hdf5" for k in (10, 20, 30, 40)]
    prob = co.read_fclib(files[-1])
    last = st.cd_last.problem
    np.testing.assert_allclose(prob.W.toarray(), last.W.toarray(), rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(prob.q, last.q, rtol=1e-12, atol=1e-300)
    sol = co.solve_contact(prob, method="nsgs", tol=1e-10)
    assert sol.status == "solved"
    # W may be singular (r not unique); the velocities are
    u_step = last.W @ st.cd_impulse.ravel() + last.q
    np.testing.assert_allclose(sol.u, u_step, atol=1e-6 * np.abs(last.q).max())


def test_generate_cd_biaxial_reaches_the_static_rule() -> None:
    proto = BiaxialCompression(n=30)
    res = generate(proto, 3, engine="cd")
    assert res.status == "static" and res.check.met
    assert res.state.integrator == "moreau_jean"
    assert res.state.dt == pytest.approx(cd_time_step(proto.r_min + proto.r_max, proto.density, proto.pressure))
    net = res.network
    assert net.meta["engine"] == "cd" and net.n_contacts > 0
    sol = co.solve_static(net, friction=True)
    assert sol.status == "solved"
    # the CD forces themselves balance the particles to the stopping rule's tolerance
    assert res.check.residual <= proto.force_tol


def test_cd_refuses_what_it_cannot_run(tmp_path) -> None:
    with pytest.raises(OptionError, match="simple_shear"):
        generate(SimpleShear(n=20), 0, engine="cd")
    with pytest.raises(OptionError, match="engine"):
        generate(BiaxialCompression(n=12), 0, engine="dem")
    with pytest.raises(OptionError, match="dump_steps"):
        generate(BiaxialCompression(n=12), 0, dump_steps=tmp_path)
    with pytest.raises(OptionError, match="time step"):
        new_state(np.zeros((1, 2)), [0.01], law_pp=ContactLaw("linear", 1e5, 0.2, 0.0), integrator="moreau_jean")


def test_resume_with_the_other_engine_is_refused(tmp_path) -> None:
    ck = tmp_path / "ck.npz"
    proto = BiaxialCompression(n=12, max_compress_steps=20, max_relax_steps=5)
    generate(proto, 0, engine="cd", checkpoint=ck)
    with pytest.raises(OptionError, match="cd engine"):
        generate(proto, 0, engine="md", checkpoint=ck, resume=True)


def test_cli_generate_engine_cd(tmp_path, capsys) -> None:
    from contactopt.cli import main

    out = tmp_path / "b.npz"
    code = main(["generate", "biaxial", "--engine", "cd", "--n", "12", "--json", "--out", str(out),
                 "--dump-steps", str(tmp_path / "steps"), "--dump-every", "500", "--progress", "0"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["engine"] == "cd" and summary["status"] == "static"
    assert co.read(out).meta["source"] == "contactopt.cd"
    assert any((tmp_path / "steps").glob("step_*.hdf5"))
    assert main(["generate", "biaxial", "--n", "12", "--dt", "1e-4"]) == 2
