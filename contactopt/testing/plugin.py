"""pytest plugin: contactopt's cases and force assertions as fixtures.

Registered under the ``pytest11`` entry point ``contactopt.testing.plugin``
(the module's own name), so pytest loads it in every project where
contactopt is installed; ``-p contactopt.testing.plugin`` or
``pytest_plugins = ["contactopt.testing.plugin"]`` load it where entry points
are not (``PYTEST_DISABLE_PLUGIN_AUTOLOAD``, a source checkout), and loading
it both ways is harmless (one name); ``-p no:contactopt.testing.plugin``
disables it. Importing it costs the import of contactopt itself (the
package imports its compiled kernels) and of this small subpackage; no
network is built before a test uses a case.

Fixtures
--------
``contactopt_case``
    A :class:`contactopt.testing.Case`, the test run once per registered
    case (ids: the case names); ``@pytest.mark.contactopt_cases(kind, dim=,
    friction=, names=)`` narrows the cases (the arguments of
    :func:`contactopt.testing.cases.select`).
``assert_admissible``, ``assert_same_force_set``, ``assert_counts``
    The functions of :mod:`contactopt.testing`.

Examples
--------
A user's test module::

    import pytest

    @pytest.mark.contactopt_cases("hyperstatic", dim=2)
    def test_my_solver(contactopt_case, assert_admissible):
        net = contactopt_case.network()
        assert_admissible(net, my_solver(net, friction=contactopt_case.friction))
"""

from __future__ import annotations

from collections.abc import Callable

import pytest

from . import asserts
from .cases import Case, select

MARKER = "contactopt_cases"


def pytest_configure(config: pytest.Config) -> None:
    """Declare the ``contactopt_cases`` marker."""
    config.addinivalue_line(
        "markers",
        f"{MARKER}(kind=None, dim=None, friction=None, names=None): the registered contactopt cases the "
        "contactopt_case fixture runs over (contactopt.testing.cases.select)",
    )


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Parametrise ``contactopt_case`` over the selected cases (all, or the ``contactopt_cases`` marker's)."""
    if "contactopt_case" not in metafunc.fixturenames:
        return
    marker = metafunc.definition.get_closest_marker(MARKER)
    args, kwargs = (marker.args, marker.kwargs) if marker is not None else ((), {})
    chosen = select(*args, **kwargs)
    if not chosen:
        call = ", ".join([repr(a) for a in args] + [f"{k}={v!r}" for k, v in kwargs.items()])
        raise pytest.UsageError(f"{metafunc.definition.nodeid}: @pytest.mark.{MARKER}({call}) selects no "
                                "registered case")
    metafunc.parametrize("contactopt_case", chosen, ids=[c.name for c in chosen], indirect=True)


@pytest.fixture
def contactopt_case(request: pytest.FixtureRequest) -> Case:
    """One registered case (parametrised by :func:`pytest_generate_tests`)."""
    return request.param  # type: ignore[no-any-return]


@pytest.fixture
def assert_admissible() -> Callable[..., None]:
    """:func:`contactopt.testing.assert_admissible`."""
    return asserts.assert_admissible


@pytest.fixture
def assert_same_force_set() -> Callable[..., None]:
    """:func:`contactopt.testing.assert_same_force_set`."""
    return asserts.assert_same_force_set


@pytest.fixture
def assert_counts() -> Callable[..., None]:
    """:func:`contactopt.testing.assert_counts`."""
    return asserts.assert_counts
