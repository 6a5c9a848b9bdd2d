"""Old import paths kept for one release: a module that moved leaves a shim at its old path.

A shim is three lines::

    from kinematics.deprecation import moved
    from moo.search import run as _new

    __all__ = moved(globals(), _new)

:func:`moved` copies the public names of the new module(s) into the shim's namespace, so that
``from moo.search.run import run_study`` gives the very object ``moo.search.run`` holds, and warns once
(a module body runs once per process) with a :class:`DeprecationWarning` that names the new
import: ``moo.search.run is moo.search.run since 0.2; import from there``. The warning is attributed
to the line that imported the old path, so Python's default filters show it in a script.
"""

from __future__ import annotations

import inspect
import types
import warnings
from collections.abc import MutableMapping

SINCE = "0.2"


def public_names(module: types.ModuleType) -> list[str]:
    """The names a module offers: its ``__all__``, else its own functions and classes and its
    upper-case constants (not what it imported from elsewhere, nor modules)."""
    names = getattr(module, "__all__", None)
    if names is not None:
        return list(names)
    out = []
    for name, value in vars(module).items():
        if name.startswith("_") or name == "TYPE_CHECKING" or isinstance(value, types.ModuleType):
            continue
        if inspect.isclass(value) or inspect.isfunction(value):
            if getattr(value, "__module__", None) == module.__name__:
                out.append(name)
        elif name.isupper():
            out.append(name)
    return out


def message(old: str, new: tuple[str, ...]) -> str:
    """The warning of a shim: ``old is new since 0.2; import from there``."""
    where = new[0] if len(new) == 1 else ", ".join(new[:-1]) + " and " + new[-1]
    return f"{old} is {where} since {SINCE}; import from there"


def moved(namespace: MutableMapping[str, object], *new: types.ModuleType, note: str = "") -> list[str]:
    """Make the module whose globals are ``namespace`` a deprecated alias of the ``new``
    module(s): their public names (the first module's on a clash) are copied in, unless the
    shim defines the name itself, and a DeprecationWarning names the new import (``note`` is
    added to it). Returns the shim's ``__all__``."""
    if not new:
        raise TypeError("moved() needs at least one new module")
    names: list[str] = []
    for module in new:
        for name in public_names(module):
            if name not in names:
                names.append(name)
                namespace.setdefault(name, getattr(module, name))
    text = message(str(namespace["__name__"]), tuple(m.__name__ for m in new))
    # 1: this function, 2: the shim's body, 3: the import (importlib's own frames are skipped)
    warnings.warn(text + (f" ({note})" if note else ""), DeprecationWarning, stacklevel=3)
    return names
