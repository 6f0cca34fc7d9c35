"""``contactopt generate ... --engine md`` end to end, and the shear protocols on tiny systems."""

import json

import numpy as np
import pytest

from contactopt import io as cio
from contactopt.assembly import body_residuals, dof_map, equilibrium_matrix, load_vector
from contactopt.cli import main
from contactopt.md.protocols import BiaxialCompression, BiaxialShear, SimpleShear, generate


def test_generate_biaxial_cli(tmp_path, capsys):
    out = tmp_path / "bi.npz"
    code = main(["generate", "biaxial", "--engine", "md", "--n", "30", "--seed", "1", "--out", str(out), "--json",
                 "--progress", "2000"])
    assert code == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    assert summary["status"] == "static" and summary["network"]["n_particles"] == 30
    assert "[compress] step 2000" in cap.err  # progress lines
    net = cio.read(out)
    assert net.forces is not None
    assert np.max(np.abs(body_residuals(net, net.forces))) / net.forces[:, 0].mean() < 5e-3


def test_generate_snapshots(tmp_path, capsys):
    snaps = tmp_path / "snaps"
    code = main(["generate", "biaxial", "--n", "20", "--seed", "2", "--out", str(tmp_path / "b.json"),
                 "--snapshots", str(snaps), "--snapshot-every", "1000", "--progress", "0"])
    assert code == 0
    files = sorted(snaps.glob("biaxial-*.npz"))
    assert len(files) >= 2
    steps = [cio.read(f).meta["md_step"] for f in files]
    assert steps == sorted(steps) and steps[0] == 1000
    assert "static" in capsys.readouterr().out


def test_snapshot_every_needs_a_folder(capsys):
    assert main(["generate", "biaxial", "--n", "10", "--snapshot-every", "10"]) == 2
    assert "--snapshot-every: needs --snapshots DIR" in capsys.readouterr().err


def test_generate_rejects_system_for_biaxial(capsys):
    assert main(["generate", "biaxial", "--system", "A", "--n", "10"]) == 2
    assert "--system: only for the 'shear' protocol" in capsys.readouterr().err


def test_biaxial_shear_records_networks():
    prep = BiaxialCompression(n=40, ke_tol=1e-4, force_tol=1e-2)
    proto = BiaxialShear(system="B", n=40, max_strain=0.02, record_every=100, prepare=prep)
    res = generate(proto, seed=0, progress_every=0)
    assert res.status == "sheared"
    assert len(res.records) >= 2
    for net in res.records:
        assert net.forces is not None and "z_force_carrying" in net.meta
    kinds = {b.name: b.dofs for b in res.network.boundaries}
    assert kinds["x+"][0] == "loaded"


def test_simple_shear_lees_edwards():
    proto = SimpleShear(n=60, phi=0.8, compress_rate=20.0, shear_rate=20.0, periods=1)
    res = generate(proto, seed=0, progress_every=0)
    assert res.status == "sheared"
    assert len(res.records) == 1
    net = res.records[0]
    assert net.cell is not None and net.cell.stress is not None
    # the packing resists the shear v_x = gamma_dot y: sigma_xy < 0 in the compression-positive convention
    sigma = net.cell.stress
    assert sigma[0, 1] < -0.05 * sigma[0, 0] and sigma[0, 0] > 0
    # a sheared packing is not static: on each particle H r + F is the MD's net force m a (to 1e-9 <N>,
    # compared with the MD's own force arrays at the recorded step), and it is not small
    state = res.state
    assert state.step == net.meta["md_step"]
    dofs = dof_map(net, friction=True)
    g = equilibrium_matrix(net, friction=True) @ net.forces.ravel() + load_vector(net, friction=True)
    mean_n = float(net.forces[:, 0].mean())
    np.testing.assert_allclose(g[dofs.particle_translation], state.force, rtol=0, atol=1e-9 * mean_n)
    np.testing.assert_allclose(g[dofs.particle_rotation], state.torque, rtol=0,
                               atol=1e-9 * mean_n * float(state.radius.max()))
    assert np.abs(g[dofs.particle_translation]).max() > 1e-2 * mean_n
    # the cell rows balance exactly: the exported sigma_0 is the Love-Weber stress of the exported forces
    cell_rows = dofs.kind == 2
    assert cell_rows.sum() == 3
    np.testing.assert_allclose(g[cell_rows], 0.0, atol=1e-12 * net.cell.volume * float(np.trace(sigma)))


def test_simple_shear_rate_must_be_positive():
    from contactopt.errors import OptionError

    with pytest.raises(OptionError, match="shear_rate: must be positive"):
        SimpleShear(shear_rate=-1.0)


def test_unknown_shear_system():
    from contactopt.errors import OptionError

    with pytest.raises(OptionError, match="unknown shear system 'D'"):
        BiaxialShear(system="D")
