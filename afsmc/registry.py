"""The registry of controllers: entry points of the group ``afsmc_study.controllers``.

Every controller, built-in or not, is a *factory*: a callable that takes keyword parameter
overrides and returns a :class:`~afsmc.controller.Controller`. Factories are found through
the entry-point group :data:`GROUP`; the built-in ones are declared the same way in this
project's ``pyproject.toml``, so the paper's package never imports the baselines::

    [project.entry-points."afsmc_study.controllers"]
    afsmc = "afsmc.adaptive:make_afsmc"

Entry points are read once per process (Dask workers included, since each reads its own
environment) and loaded on first use. A plugin that fails to load is skipped with a
``RuntimeWarning`` naming it when controllers are listed, and raises
:class:`ControllerLoadError` naming it when it is asked for. :func:`register_controller` adds a
factory at run time (tests, notebooks); such a factory exists only in the process that
registered it.
"""

from __future__ import annotations

import difflib
import importlib.metadata
import sys
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from afsmc.controller import Controller

__all__ = [
    "GROUP",
    "ControllerLoadError",
    "available_controllers",
    "controller_origin",
    "load_failures",
    "make_controller",
    "refresh",
    "register_controller",
    "resolve_controller",
    "split_overrides",
    "unregister_controller",
]

GROUP = "afsmc_study.controllers"
"""The entry-point group controllers are registered under."""

Factory = Callable[..., Controller]


class ControllerLoadError(ImportError):
    """A controller's entry point exists but its factory could not be loaded."""


@dataclass
class _Source:
    """Where a factory comes from; ``factory`` and ``error`` are filled when it is loaded."""

    name: str
    target: str
    distribution: str
    version: str
    entry_point: importlib.metadata.EntryPoint | None = None
    factory: Factory | None = None
    error: str | None = None

    def load(self) -> Factory | None:
        if self.factory is None and self.error is None and self.entry_point is not None:
            try:
                obj = self.entry_point.load()
                if not callable(obj):
                    raise TypeError(f"{self.target} is a {type(obj).__name__}, not a factory")
                self.factory = obj
            except Exception as exc:  # a plugin's bug: name it, never take the registry down
                self.error = f"{type(exc).__name__}: {exc}"
        return self.factory

    def failure(self) -> str:
        return (
            f"controller {self.name!r} ({self.target}, from {self.distribution} "
            f"{self.version}) failed to load: {self.error}"
        )


_runtime: dict[str, _Source] = {}
_plugins: dict[str, _Source] | None = None
_warned: set[str] = set()


def refresh() -> None:
    """Forget the entry points read so far; the next look-up reads them again.

    Call it after installing or removing a plugin in a running process.
    """
    global _plugins
    _plugins = None
    _warned.clear()
    importlib.invalidate_caches()


def _discovered() -> dict[str, _Source]:
    global _plugins
    if _plugins is None:
        found: dict[str, _Source] = {}
        for ep in importlib.metadata.entry_points(group=GROUP):
            dist = ep.dist.name if ep.dist is not None else "unknown"
            version = ep.dist.version if ep.dist is not None else "unknown"
            if ep.name in found:
                first = found[ep.name]
                if (first.target, first.distribution) != (ep.value, dist):
                    warnings.warn(
                        f"controller {ep.name!r} is declared by {first.distribution} "
                        f"({first.target}) and by {dist} ({ep.value}); using the "
                        "first",
                        RuntimeWarning,
                        stacklevel=3,
                    )
                continue
            found[ep.name] = _Source(ep.name, ep.value, dist, version, entry_point=ep)
        _plugins = found
    return _plugins


def _sources() -> dict[str, _Source]:
    return {**_discovered(), **_runtime}


def available_controllers() -> list[str]:
    """Names of every controller that loads, sorted.

    A plugin whose factory fails to load is left out with a ``RuntimeWarning`` naming it
    (once per process).

    Returns
    -------
    list of str
        The names of the entry points and of the controllers registered at run time whose
        factories load.
    """
    names = []
    for name, source in _sources().items():
        if source.load() is not None:
            names.append(name)
        elif name not in _warned:
            _warned.add(name)
            warnings.warn(source.failure(), RuntimeWarning, stacklevel=2)
    return sorted(names)


def load_failures() -> dict[str, str]:
    """Each controller whose factory fails to load, with the reason.

    Returns
    -------
    dict of str to str
        Name → message naming the entry point, its distribution and version, and the error
        (empty when every factory loads).
    """
    return {name: source.failure() for name, source in _sources().items() if source.load() is None}


def _source(name: object) -> _Source:
    """The source registered as ``name``; else a :class:`KeyError` listing the known names (and
    the closest, for a str; for anything else, that a name is a str)."""
    sources = _sources()
    if isinstance(name, str) and name in sources:  # the type first: a list is unhashable
        return sources[name]
    known = sorted(sources)
    hint = (
        ", ".join(known)
        if known
        else f"none: no entry point in the group {GROUP!r} (is afsmc-study installed?)"
    )
    if not isinstance(name, str):
        raise KeyError(
            f"controller: got {name!r} (a {type(name).__name__}), expected a controller name "
            f"(a str), one of {hint}"
        )
    close = difflib.get_close_matches(name, known, n=1)
    hint += f"; did you mean {close[0]!r}?" if close else ""
    raise KeyError(f"controller: unknown name {name!r}, expected one of {hint}")


def resolve_controller(name: str) -> Factory:
    """The factory registered as ``name``.

    Parameters
    ----------
    name : str
        The controller's registry name, e.g. ``"afsmc"``.

    Returns
    -------
    callable
        The factory: keyword overrides → :class:`~afsmc.controller.Controller` (a controller
        registered at run time first, else the entry point's, loaded on first use).

    Raises
    ------
    ControllerLoadError
        If ``name`` is registered but its factory fails to load (the message names the entry
        point, its distribution and the error).
    KeyError
        If no controller of that name is registered, a name that is not a str included (the
        message lists the known ones).
    """
    source = _source(name)
    factory = source.load()
    if factory is None:
        raise ControllerLoadError(source.failure())
    return factory


def make_controller(name: str, /, **overrides: Any) -> Controller:
    """Build the registered controller ``name`` with parameter ``overrides``.

    Parameters
    ----------
    name : str
        A registered name (see :func:`available_controllers`).
    **overrides
        Keyword parameters of the controller's factory (``name`` among them: the label
        carried into results).

    Returns
    -------
    Controller

    Raises
    ------
    KeyError, ControllerLoadError
        As :func:`resolve_controller`.
    TypeError, ValueError
        From the factory, naming the parameter it rejects.
    """
    return resolve_controller(name)(**overrides)


def register_controller(name: str, factory: Factory | None = None, *, replace: bool = False) -> Any:
    """Register ``factory`` under ``name`` in this process (tests, notebooks).

    Use it as ``register_controller("pd", make_pd)`` or as a decorator
    ``@register_controller("pd")``. An installed package registers through the entry-point
    group :data:`GROUP` instead, which every process (Dask workers included) sees.

    Parameters
    ----------
    name : str
        The name configs and :func:`make_controller` use.
    factory : callable, optional
        Keyword overrides → :class:`~afsmc.controller.Controller`; it must raise
        ``TypeError`` or ``ValueError`` naming the parameter on bad input.
    replace : bool
        Allow replacing a name already registered (default False).

    Returns
    -------
    callable
        ``factory`` itself, or a decorator when ``factory`` is omitted.

    Raises
    ------
    ValueError
        If ``name`` is already registered (and ``replace`` is False).
    TypeError
        If ``factory`` is not callable.
    """

    def add(factory: Factory) -> Factory:
        if not callable(factory):
            raise TypeError(f"register_controller: factory for {name!r} is not callable")
        existing = _sources().get(name)
        if existing is not None and existing.factory is not factory and not replace:
            raise ValueError(
                f"register_controller: the name {name!r} is already registered "
                f"({existing.target}); pass replace=True to replace it"
            )
        module = getattr(factory, "__module__", None) or "__main__"
        dist, version = _distribution_of(module)
        target = f"{module}:{getattr(factory, '__qualname__', repr(factory))}"
        _runtime[name] = _Source(name, target, dist, version, factory=factory)
        return factory

    return add if factory is None else add(factory)


def unregister_controller(name: str) -> None:
    """Remove a controller registered with :func:`register_controller` (no-op if absent).

    Parameters
    ----------
    name : str
        The name it was registered under (an entry point's controller stays).
    """
    _runtime.pop(name, None)


def controller_origin(name: str) -> tuple[str, str]:
    """The distribution providing controller ``name`` and its version, for manifests.

    Parameters
    ----------
    name : str
        The controller's registry name.

    Returns
    -------
    distribution : str
        The entry point's distribution (``"unknown"`` without one); for a controller
        registered at run time, the distribution of its factory's package, else a label
        saying it was registered at run time.
    version : str
        That distribution's version (``"unknown"`` or ``"unversioned"`` when there is none).

    Raises
    ------
    KeyError
        If ``name`` is not registered (or not a str).
    """
    source = _source(name)
    return source.distribution, source.version


def _distribution_of(module: str) -> tuple[str, str]:
    top = module.split(".")[0]
    for dist in importlib.metadata.packages_distributions().get(top, []):
        try:
            return dist, importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:  # pragma: no cover
            continue
    where = "this session" if top == "__main__" or top not in sys.modules else top
    return f"{where} (registered at run time)", "unversioned"


_PENDULUM_NOMINAL: Any = object()
"""Marks "no default given" in :func:`split_overrides`: the pendulum's nominal model."""


def split_overrides(
    owner: str,
    overrides: dict[str, Any],
    fields: Iterable[str],
    default_nominal: Any = _PENDULUM_NOMINAL,
) -> tuple[Any, str, dict[str, Any]]:
    """Take ``nominal`` and ``name`` out of a factory's overrides; check the rest are ``fields``.

    Parameters
    ----------
    owner : str
        The factory's registry name (used in messages and as the default ``name``).
    overrides : dict
        The keyword overrides the factory received.
    fields : iterable of str
        The parameter names the factory accepts.
    default_nominal : object, optional
        The nominal model when the overrides give none. Left out: the pendulum's
        :data:`afsmc.plant.NOMINAL` (a controller of the pendulum); a controller of another
        plant passes its own default, or None to build it from its plant's declaration.

    Returns
    -------
    nominal : object
        The controller's nominal model (``overrides["nominal"]``, else ``default_nominal``).
    name : str
        The registry name carried into results (default ``owner``).
    params : dict
        The remaining overrides, all of them known fields.

    Raises
    ------
    TypeError
        Naming every unknown parameter and the known ones.
    """
    if default_nominal is _PENDULUM_NOMINAL:
        from afsmc.plant import NOMINAL

        default_nominal = NOMINAL
    rest = dict(overrides)
    nominal = rest.pop("nominal", default_nominal)
    name = rest.pop("name", owner)
    known = set(fields)
    unknown = sorted(set(rest) - known)
    if unknown:
        close = [
            f"{given!r} → {match[0]!r}"
            for given in unknown
            if (match := difflib.get_close_matches(given, sorted(known), n=1))
        ]
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise TypeError(
            f"{owner}: unknown parameter(s) {', '.join(unknown)}; expected some of "
            f"{', '.join(sorted(known))}{hint}"
        )
    return nominal, name, rest
