"""pytest plugin: contactopt's cases and force assertions as fixtures.

Registered under the ``pytest11`` entry point ``contactopt_pytest`` (the
module's own name), so pytest loads it in every project where contactopt is
installed; ``-p contactopt_pytest`` or ``pytest_plugins = ["contactopt_pytest"]``
load it where entry points are not (``PYTEST_DISABLE_PLUGIN_AUTOLOAD``, a
source checkout), and loading it both ways is harmless (one name);
``-p no:contactopt_pytest`` disables it. It is a top-level module, not part of
the ``contactopt`` package, so that loading it imports nothing heavy: contactopt
(and its compiled kernels) is imported only when a test uses one of its
fixtures.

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
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from contactopt.testing import Case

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
    from contactopt.testing.cases import select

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
    from contactopt.testing import assert_admissible as f

    return f


@pytest.fixture
def assert_same_force_set() -> Callable[..., None]:
    """:func:`contactopt.testing.assert_same_force_set`."""
    from contactopt.testing import assert_same_force_set as f

    return f


@pytest.fixture
def assert_counts() -> Callable[..., None]:
    """:func:`contactopt.testing.assert_counts`."""
    from contactopt.testing import assert_counts as f

    return f
