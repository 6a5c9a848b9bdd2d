"""Package namespaces that load their modules on first use (PEP 562).

A package's ``__init__`` names where each of its public names lives, in one table, instead of
importing every module up front::

    __getattr__, __dir__ = lazy_names(__name__, {
        ".space": ("DesignSpace", "Variable"),
        "kinematics.errors": ("InputError",),
    })

``from moo import Study`` then imports ``moo.study`` (and what it needs) and no other module of
the package, so that a command line that only parses its arguments (``cedo --help``) does not
load numba, trimesh or pymoo. The names are the same objects as with plain imports; the first
lookup binds the name in the package, so later ones are plain attribute reads.

A name that is also a submodule's name (``ergo.evaluate``, ``kinematics.mocap.body_frame``)
cannot be lazy: importing the submodule would bind the module over it. Such packages import
that module eagerly.

``tests/test_architecture.py`` and ``tests/test_rooms.py`` read these tables as imports.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from collections.abc import Callable, Mapping, Sequence


def lazy_names(package: str, table: Mapping[str, Sequence[str]]) -> tuple[Callable[[str], object],
                                                                           Callable[[], list[str]]]:
    """The module-level ``__getattr__`` and ``__dir__`` of ``package``.

    Parameters
    ----------
    package : the package's ``__name__``
    table : {module: names}; a module is absolute (``"kinematics.errors"``) or relative to the
        package (``".space"``, ``"..geometry"``), as in an import statement

    Any other name is a submodule, imported on first use (``package.submodule`` works after
    ``import package``, as when the package imported its modules up front), or an AttributeError.
    """
    home: dict[str, str] = {}
    for module, names in table.items():
        for name in names:
            if name in home:
                raise ValueError(f"{package}: {name!r} is listed under both {home[name]!r} and {module!r}")
            home[name] = module

    def __getattr__(name: str) -> object:
        module = home.get(name)
        if module is not None:
            value = getattr(importlib.import_module(module, package), name)
            setattr(sys.modules[package], name, value)
            return value
        # a submodule, as an eager __init__ that imported it had made it an attribute
        if not name.startswith("_") and importlib.util.find_spec(f"{package}.{name}") is not None:
            return importlib.import_module(f"{package}.{name}")
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(home))

    return __getattr__, __dir__
