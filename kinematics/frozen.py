"""A read-only, hashable, picklable mapping for the fields of frozen dataclasses.

``types.MappingProxyType`` cannot be pickled, and models cross process boundaries (joblib).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterator, Mapping
from typing import Any


class FrozenMap(Mapping):
    """An immutable mapping; insertion order is kept."""

    __slots__ = ("_data",)

    def __init__(self, data: Mapping | None = None, **kwargs: Any) -> None:
        object.__setattr__(self, "_data", dict(data or {}, **kwargs))

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self) -> Iterator:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        return hash(tuple(self._data.items()))

    def __setattr__(self, name, value):
        raise AttributeError("FrozenMap is read-only")

    def __reduce__(self):
        return (FrozenMap, (self._data,))

    def __repr__(self) -> str:
        return f"FrozenMap({self._data!r})"


class DerivedCache:
    """Mixin for frozen, identity-compared objects: data derived from the object, built on first
    use and kept with it, so a cache lives and dies with what it caches (no module-level store
    keyed by objects). The store is never pickled: a worker rebuilds what it needs (FCL objects,
    for one, cannot be pickled)."""

    def derived(self, key: Hashable, build: Callable[[], Any]) -> Any:
        """The value kept under ``key``, built by ``build()`` the first time it is asked for.
        Shared: callers never write to what they get."""
        store = self.__dict__.get("_derived_store")
        if store is None:
            store = {}
            object.__setattr__(self, "_derived_store", store)
        try:
            return store[key]
        except KeyError:
            got = store[key] = build()
            return got

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("_derived_store", None)
        return state
