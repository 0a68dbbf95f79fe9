"""Docstring examples of the installed package run as tests."""

import doctest
import importlib
import pkgutil

import pytest

import gsp_jax

#: Every module of the package, subpackages included (``walk_packages``: a top-level listing
#: would silently drop the doctests of modules inside subpackages). ``__main__`` modules run a
#: command when imported, so they are left out.
MODULES = [
    m.name
    for m in pkgutil.walk_packages(gsp_jax.__path__, "gsp_jax.")
    if not m.name.endswith("__main__")
]


def test_discovery_walks_the_subpackages():
    """The doctest of a module inside a subpackage is found (reference_jacobian's is)."""
    assert "gsp_jax.jacobians._reference" in MODULES
    assert len(MODULES) > 60


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
