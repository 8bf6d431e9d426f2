"""The examples in the docstrings of fdem run and say what they print."""

import doctest
import importlib

import pytest

MODULES = ["fdem.materials", "fdem.scene.scene", "fdem.scene.items", "fdem.solver",
           "fdem.cohesive", "fdem.mesh"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    failures, tried = doctest.testmod(
        module, optionflags=doctest.ELLIPSIS | doctest.IGNORE_EXCEPTION_DETAIL)
    assert tried > 0
    assert failures == 0
