"""Docstring examples of the installed package run as tests."""

import doctest
import importlib
import pkgutil

import pytest

import gsp_jax

MODULES = [m.name for m in pkgutil.iter_modules(gsp_jax.__path__, "gsp_jax.")]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
