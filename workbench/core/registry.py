"""Name → plug-in registries, and the one way plug-ins are found.

Every plug-in kind (formulations, solvers, renderers, filters, deformations, steppers,
executors, experiments, studies, identifiable models, …) is a :class:`Registry` with a *home*:
the package (or module) its plug-ins live in. A plug-in is one module of the home that
registers itself (``@SOLVERS.register("ipopt")``, ``RENDERERS.add(...)``, a helper such as
``register_experiment(...)``); the first lookup or listing imports the home — every module of a
package, sub-packages included, in name order, skipping names that start with ``_`` — so adding
a plug-in file needs no list edited anywhere. A name read from a file is looked up here, never
imported.

A home module may instead *declare* its plug-ins as data: a registry made with
``declared="EXPERIMENTS"`` reads that module attribute (a list or tuple of objects with a
``name``, or for a single declaration such as ``PROBLEM`` one object) from every home module it
imports, and :meth:`Registry.read` reads it from any other module — a user's problem file loaded
by path goes through the same call. ``admit`` checks (and prepares) an object before it is
registered, whichever way it arrives.

The home is named by a string and imported with :mod:`importlib` when first needed: the
registry's module does not import its plug-ins (they import it), so discovery adds no edge to
the import layers (``tests/test_layers.py`` reads ``import`` statements only).
"""
from __future__ import annotations

import importlib
import pkgutil
import sys
from contextlib import contextmanager
from typing import Any, Callable, Generic, Iterator, TypeVar

T = TypeVar("T")

__all__ = ["Registry", "home_modules"]


def home_modules(home: str) -> list[str]:
    """The modules a home stands for, in import order: the module itself, and for a package
    every module below it (sub-packages included) by name, names starting with ``_`` left out."""
    module = importlib.import_module(home)
    names = [home]
    path = getattr(module, "__path__", None)
    if path is not None:
        found = (info.name for info in pkgutil.walk_packages(path, f"{home}."))
        names += sorted(n for n in found if not any(part.startswith("_") for part in n[len(home) + 1:].split(".")))
    return names


def _registering_module() -> str:
    """The module whose top-level code is running the registration: a plug-in's own module, as
    plug-ins register when their module is imported (a registration made in a function at run
    time, e.g. in a test, gets the module the program started in)."""
    frame, fallback = sys._getframe(1), None
    while frame is not None:
        name = frame.f_globals.get("__name__", "?")
        if name != __name__:
            if frame.f_code.co_name == "<module>":
                return name
            fallback = fallback or name
        frame = frame.f_back
    return fallback or "?"


class Registry(Generic[T]):
    """Plug-ins registered by name, looked up with a clear error for unknown names.

    ``home``: the package or module whose import registers the plug-ins (None: only explicit
    registrations, e.g. in a test); ``declared``: the module attribute through which home
    modules declare plug-ins as data (``single``: it holds one object, not a list); ``admit``:
    a check run on every object before it is registered; ``module``: the module that made the
    registry. Lookups and listings (``get``, ``names``, ``items``, ``in``,
    ``len``, iteration) import it first, once. The order of the names is the order of
    registration (for a home imported whole: its modules by name, a module's own imports first).
    """

    def __init__(self, kind: str, home: str | None = None, declared: str | None = None, single: bool = False,
                 admit: Callable[[T], None] | None = None) -> None:
        self.kind = kind
        self.home = home
        self.declared, self.single, self.admit = declared, bool(single), admit
        self.module = sys._getframe(1).f_globals.get("__name__", "?")  # where the registry is defined
        self._items: dict[str, T] = {}
        self._origins: dict[str, str] = {}
        self._state = "new" if home else "done"  # new → discovering → done

    # ------------------------------------------------------------------ discovery
    def discover(self) -> "Registry[T]":
        """Import the home (once) so that every plug-in in it has registered. A lookup made
        while the home is being imported sees what has registered so far."""
        if self._state != "new":
            return self
        self._state = "discovering"
        try:
            for name in home_modules(self.home):
                self.read(importlib.import_module(name))
        except BaseException:
            self._state = "new"
            raise
        self._state = "done"
        return self

    def read(self, module: Any, where: str | None = None) -> list[T]:
        """Register what ``module`` declares in the attribute :attr:`declared` (nothing when the
        registry reads no attribute or the module has none) and return those objects. An
        object already registered under its name (the module registered it itself, or was read
        before) is not registered again. A declaration of the wrong shape, an object without a
        name, one refused by ``admit`` or a name taken by another object is a ValueError that
        names the module (``where``, default its name) and the attribute."""
        if self.declared is None or not hasattr(module, self.declared):
            return []
        where = where or getattr(module, "__name__", "?")
        value = getattr(module, self.declared)
        if self.single:  # e.g. PROBLEM: one object (EXPERIMENTS: a list of them)
            items = [] if value is None else [value]
        elif isinstance(value, (list, tuple)):
            items = list(value)
        else:
            raise ValueError(f"{where}: {self.declared} must be a list of {self.kind} declarations, "
                             f"got {type(value).__name__}")
        for item in items:
            name = getattr(item, "name", None)
            if name in self._items and self._items[name] is item:
                continue
            try:
                if self.admit is not None:
                    self.admit(item)
                self._put(name, item, origin=getattr(module, "__name__", where))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{where}: {self.declared}: {exc}") from None
        return items

    def origin(self, name: str) -> str:
        """The module that registered ``name``."""
        self.get(name)
        return self._origins[name]

    # ------------------------------------------------------------------ registration
    def _put(self, name: str, obj: T, origin: str | None = None) -> None:
        if not isinstance(name, str) or not name:
            raise ValueError(f"{self.kind}: a plug-in name must be a non-empty string, got {name!r}")
        if name in self._items:
            raise ValueError(f"{self.kind} {name!r} is registered twice (first by {self._origins[name]})")
        self._items[name] = obj
        self._origins[name] = origin or _registering_module()

    def register(self, name: str) -> Callable[[T], T]:
        """Decorator: register the class or function under ``name`` and set its ``name``."""
        def deco(obj: T) -> T:
            self._put(name, obj)
            setattr(obj, "name", name)
            return obj
        return deco

    def add(self, name: str, obj: T) -> T:
        """Register ``obj`` under ``name`` (no attribute is set on it; ``admit`` checks it first)."""
        if self.admit is not None:
            self.admit(obj)
        self._put(name, obj)
        return obj

    def remove(self, name: str) -> T:
        """Unregister ``name`` and return what was registered (ValueError if unknown)."""
        obj = self.get(name)
        del self._items[name], self._origins[name]
        return obj

    @contextmanager
    def scope(self) -> Iterator["Registry[T]"]:
        """``with REGISTRY.scope(): …``: whatever is registered or removed inside is undone on
        exit (a test's throw-away plug-ins never leak into other tests)."""
        self.discover()
        items, origins = dict(self._items), dict(self._origins)
        try:
            yield self
        finally:
            self._items.clear(), self._items.update(items)
            self._origins.clear(), self._origins.update(origins)

    # ------------------------------------------------------------------ lookup
    def get(self, name: str) -> T:
        self.discover()
        try:
            return self._items[name]
        except (KeyError, TypeError):
            raise ValueError(f"unknown {self.kind} {name!r}; known: {', '.join(self._items) or 'none'}") from None

    def names(self) -> list[str]:
        self.discover()
        return list(self._items)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __contains__(self, name: object) -> bool:
        self.discover()
        try:
            return name in self._items
        except TypeError:  # an unhashable name is simply not registered
            return False

    def __len__(self) -> int:
        self.discover()
        return len(self._items)

    def items(self) -> list[tuple[str, T]]:
        self.discover()
        return list(self._items.items())

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, home={self.home!r})"
