"""The Examples in the package's docstrings run (every documented example is tested)."""

import doctest
import importlib
import pkgutil

import pytest

import barcontact

MODULES = sorted(m.name for m in pkgutil.walk_packages(barcontact.__path__, "barcontact.")
                 if not m.name.endswith("__main__"))


@pytest.mark.parametrize("name", ["barcontact", *MODULES])
def test_docstring_examples(name):
    module = importlib.import_module(name)
    failed, _ = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert failed == 0
