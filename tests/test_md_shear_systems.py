"""Systems A and C of the biaxial shear: the pinned rate and pressures order the force-carrying z."""

import numpy as np

from contactopt.md.protocols import SHEAR_SYSTEMS, BiaxialCompression, BiaxialShear, generate


def _late_z(system: str) -> tuple[float, float]:
    """(z of the prepared packing, z averaged over the second half of the shear) at the pinned rate."""
    prep = BiaxialCompression(n=150, ke_tol=1e-3, force_tol=5e-2)
    res = generate(BiaxialShear(system=system, n=150, max_strain=0.3, record_every=100, prepare=prep), seed=0,
                   progress_every=0)
    assert res.status == "sheared"
    z = np.array([net.meta["z_force_carrying"] for net in res.records])
    assert z.size >= 10
    return float(z[0]), float(z[z.size // 2:].mean())


def test_pressure_orders_force_carrying_z():
    assert SHEAR_SYSTEMS["A"] > SHEAR_SYSTEMS["B"] > SHEAR_SYSTEMS["C"]
    z0_a, z_a = _late_z("A")
    z0_c, z_c = _late_z("C")
    # the lower pressure (higher inertial number) leaves fewer force-carrying contacts ...
    assert z_a > z_c + 0.3
    # ... and the fast shear carries force through fewer contacts than the static packing it starts from
    assert z_a < z0_a and z_c < z0_c
