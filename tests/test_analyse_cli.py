"""``contactopt analyse FILE [--json] [--figures DIR]`` (contactopt.commands.analyse)."""

from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from contactopt import io as cio  # noqa: E402
from contactopt.cli import main  # noqa: E402
from contactopt.library import random_network  # noqa: E402
from contactopt.stress import stress_tensor  # noqa: E402


@pytest.fixture(scope="module")
def net_file(tmp_path_factory):
    net = random_network(n=100, seed=5)
    net = net.with_forces(np.array(net.meta["r0"]))
    path = tmp_path_factory.mktemp("analyse") / "net.npz"
    cio.write(net, path)
    return net, path


def test_json_keys_and_values(net_file, tmp_path, capsys):
    net, path = net_file
    figs = tmp_path / "figs"
    assert main(["analyse", str(path), "--json", "--n-boot", "20", "--figures", str(figs)]) == 0
    rep = json.loads(capsys.readouterr().out)
    for key in ("file", "network", "options", "sample", "coordination", "histograms", "fits", "model_comparison",
                "weak_strong", "strong_network", "stress", "eq8", "fabric", "shear_contribution", "figures"):
        assert key in rep, key
    N = net.normal_forces
    assert rep["sample"]["mean_force"] == pytest.approx(N.mean())
    assert rep["weak_strong"]["weak_fraction"] == pytest.approx(np.mean(N < N.mean()))
    assert rep["weak_strong"]["pressure_share"] == pytest.approx(N[N < N.mean()].sum() / N.sum())
    # the file round trip and the command give the stress of the forces in memory
    assert np.allclose(rep["stress"]["sigma"], stress_tensor(net), rtol=1e-12)
    assert rep["stress"]["volume_method"] == "box"
    assert rep["fits"]["exponential_tail"]["n_boot"] == 20
    assert rep["fits"]["two_branch"]["derived"]["eq5_rhs"] > 0
    assert rep["coordination"]["force_carrying"]["z"] == pytest.approx(
        2 * np.sum(~net.is_wall_contact) / net.n_particles)
    assert len(rep["figures"]) == 5
    for f in rep["figures"]:
        data = open(f, "rb").read()
        assert data[:4] == b"\x89PNG" and len(data) > 5000


def test_table_output(net_file, capsys):
    _, path = net_file
    assert main(["analyse", str(path), "--n-boot", "10", "--xi", "1.5"]) == 0
    out = capsys.readouterr().out
    for text in ("Eq. 1 tail beta", "Eq. 5 beta^2", "weak / strong at xi = 1.5 <N>", "Love-Weber", "Eq. 8",
                 "model comparison", "z force-carrying"):
        assert text in out, text


def test_equal_forces_give_nulls_and_notes(tmp_path, capsys):
    net = random_network(n=36, seed=1)
    net = net.with_forces(np.ones((net.n_contacts, 1)))
    path = tmp_path / "equal.npz"
    cio.write(net, path)
    assert main(["analyse", str(path), "--json", "--n-boot", "5"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["fits"]["exponential_tail"]["defined"] is False
    assert "0 contact(s) with N/<N> > 1" in rep["fits"]["exponential_tail"]["message"]
    assert rep["weak_strong"]["weak_fraction"] == 0.0
    assert rep["weak_strong"]["predicted_general"] is None
    assert rep["model_comparison"]["best"] is None
    assert main(["analyse", str(path), "--n-boot", "5"]) == 0
    assert "undefined" in capsys.readouterr().out


def test_network_without_forces_is_an_error(tmp_path, capsys):
    path = tmp_path / "bare.npz"
    cio.write(random_network(n=16), path)
    assert main(["analyse", str(path)]) == 2
    assert "carries no contact forces" in capsys.readouterr().err


def test_exclude_walls_and_floor_are_reported(net_file, capsys):
    net, path = net_file
    assert main(["analyse", str(path), "--json", "--n-boot", "5", "--exclude-walls", "--floor", "0.8"]) == 0
    rep = json.loads(capsys.readouterr().out)
    s = rep["sample"]
    assert s["n_wall_excluded"] == int(net.is_wall_contact.sum())
    N = net.normal_forces
    inner = ~net.is_wall_contact
    assert s["n_below_floor"] == int(np.sum(inner & (N <= 0.8 * N.mean())))
    assert s["n_used"] == int(np.sum(inner & (N > 0.8 * N.mean())))
    assert rep["options"]["exclude_walls"] is True and rep["options"]["floor"] == 0.8


def test_3d_network_json_and_figures(tmp_path, capsys):
    net = random_network(n=27, dim=3, seed=2)
    net = net.with_forces(np.array(net.meta["r0"]))
    path = tmp_path / "net3.npz"
    cio.write(net, path)
    assert main(["analyse", str(path), "--json", "--n-boot", "5", "--figures", str(tmp_path / "f")]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["network"]["dim"] == 3 and len(rep["stress"]["sigma"]) == 3
    assert any(f.endswith("force_layer.png") for f in rep["figures"])
    assert "a_weak" not in rep["fabric"]  # the 2D anisotropy a is not defined in 3D
