"""The registry of plants: entry points of the group ``afsmc_study.plants``.

Every plant, built-in or not, is a :class:`~afsmc.plants.contract.Plant` declaration (or a
callable without arguments returning one) named by an entry point; the built-in plants are
declared the same way in this project's ``pyproject.toml``::

    [project.entry-points."afsmc_study.plants"]
    arm = "afsmc.plants.arm:ARM"

Entry points are read once per process and loaded on first use. A plant that fails to load, or
whose entry point names something else than a plant, raises :class:`PlantLoadError` naming it
when it is asked for and is left out (with a ``RuntimeWarning``) when plants are listed.
:func:`register_plant` adds one at run time (tests, notebooks), in this process only.
"""

from __future__ import annotations

import difflib
import importlib.metadata
import warnings

from afsmc.plants.contract import Plant

__all__ = [
    "GROUP",
    "PlantLoadError",
    "available_plants",
    "get_plant",
    "plant_module",
    "plant_origin",
    "refresh_plants",
    "register_plant",
    "unregister_plant",
]

GROUP = "afsmc_study.plants"
"""The entry-point group plants are registered under."""


class PlantLoadError(ImportError):
    """A plant's entry point exists but does not load to a :class:`Plant`."""


_entry_points: dict[str, importlib.metadata.EntryPoint] | None = None
_loaded: dict[str, Plant] = {}
_runtime: dict[str, Plant] = {}


def refresh_plants() -> None:
    """Forget the entry points read so far (call it after installing a plugin in a session)."""
    global _entry_points
    _entry_points = None
    _loaded.clear()
    importlib.invalidate_caches()


def _discovered() -> dict[str, importlib.metadata.EntryPoint]:
    global _entry_points
    if _entry_points is None:
        found: dict[str, importlib.metadata.EntryPoint] = {}
        for ep in importlib.metadata.entry_points(group=GROUP):
            found.setdefault(ep.name, ep)
        _entry_points = found
    return _entry_points


def _load(name: str, ep: importlib.metadata.EntryPoint) -> Plant:
    dist = f"{ep.dist.name} {ep.dist.version}" if ep.dist is not None else "unknown"
    try:
        obj = ep.load()
        plant = obj() if callable(obj) and not isinstance(obj, Plant) else obj
    except Exception as exc:  # a plugin's bug: name it, never take the registry down
        raise PlantLoadError(
            f"plant {name!r} ({ep.value}, from {dist}) failed to load: {type(exc).__name__}: {exc}"
        ) from exc
    if not isinstance(plant, Plant):
        raise PlantLoadError(
            f"plant {name!r} ({ep.value}, from {dist}) is a {type(plant).__name__}, "
            "expected an afsmc.plants.Plant"
        )
    if plant.name != name:
        raise PlantLoadError(
            f"plant {name!r} ({ep.value}, from {dist}) declares the name {plant.name!r}"
        )
    return plant


def get_plant(name: str) -> Plant:
    """The plant registered as ``name``.

    Parameters
    ----------
    name : str
        The plant's registry name, e.g. ``"arm"``.

    Returns
    -------
    Plant
        The plant registered at run time under ``name`` (:func:`register_plant`), else its
        entry point's declaration, loaded on first use and then kept.

    Raises
    ------
    KeyError
        If no plant has that name (the message lists the known ones and the closest), a name
        that is not a str included (the message says so).
    PlantLoadError
        If its entry point fails to load.
    """
    if not isinstance(name, str):  # before any look-up: a list is unhashable
        raise _unknown(name)
    if name in _runtime:
        return _runtime[name]
    if name in _loaded:
        return _loaded[name]
    eps = _discovered()
    if name not in eps:
        raise _unknown(name)
    plant = _load(name, eps[name])
    _loaded[name] = plant
    return plant


def _unknown(name: object) -> KeyError:
    """The :class:`KeyError` for a name no plant has, listing the known ones (and the closest,
    for a str; for anything else, that a name is a str)."""
    known = sorted({*_discovered(), *_runtime})
    if not isinstance(name, str):
        return KeyError(
            f"plant: got {name!r} (a {type(name).__name__}), expected a plant name (a str), "
            f"one of: {', '.join(known)}"
        )
    close = difflib.get_close_matches(name, known, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return KeyError(f"unknown plant {name!r}{hint}; known: {', '.join(known)}")


def available_plants() -> list[str]:
    """Names of every plant that loads, sorted (a failing plugin is warned about and left out).

    Returns
    -------
    list of str
        The names of the entry points and of the plants registered at run time that load.
    """
    names = []
    for name in sorted({*_discovered(), *_runtime}):
        try:
            get_plant(name)
        except PlantLoadError as exc:
            warnings.warn(str(exc), RuntimeWarning, stacklevel=2)
            continue
        names.append(name)
    return names


def plant_module(name: str) -> str:
    """The module that declares plant ``name`` (its entry point's, or for one registered at
    run time, the module of its derivative).

    Parameters
    ----------
    name : str
        The plant's registry name.

    Returns
    -------
    str
        The module's dotted name (empty for a run-time plant whose derivative names none).

    Raises
    ------
    KeyError
        If no plant has that name, a name that is not a str included (the message lists the
        known ones).
    """
    if not isinstance(name, str):
        raise _unknown(name)
    if name in _runtime:
        derivative = _runtime[name].derivative
        function = getattr(derivative, "py_func", derivative)
        return str(getattr(function, "__module__", "") or "")
    ep = _discovered().get(name)
    if ep is None:
        raise _unknown(name)
    return ep.value.split(":")[0].strip()


def plant_origin(name: str) -> tuple[str, str]:
    """(distribution, version) that provides plant ``name`` (``("runtime", "")`` if registered
    by :func:`register_plant`).

    Parameters
    ----------
    name : str
        The plant's registry name.

    Returns
    -------
    distribution : str
        The distribution's name; ``"runtime"`` for a plant registered at run time,
        ``"unknown"`` for a name without an entry point or an entry point without one.
    version : str
        The distribution's version; empty for ``"runtime"`` and ``"unknown"``.
    """
    if name in _runtime:
        return ("runtime", "")
    ep = _discovered().get(name)
    if ep is None or ep.dist is None:
        return ("unknown", "")
    return (ep.dist.name, ep.dist.version)


def register_plant(plant: Plant, *, replace: bool = False) -> Plant:
    """Add ``plant`` to the registry of this process.

    Parameters
    ----------
    plant : Plant
        The declaration, registered under its ``name``.
    replace : bool, optional
        Whether it may take a name already registered (default False); it then shadows
        the earlier plant, an entry point's too.

    Returns
    -------
    Plant
        ``plant`` itself.

    Raises
    ------
    TypeError
        If ``plant`` is not a :class:`Plant`.
    ValueError
        If the name is taken and ``replace`` is false.
    """
    if not isinstance(plant, Plant):
        raise TypeError(f"register_plant: got {type(plant).__name__}, expected a Plant")
    if not replace and (plant.name in _runtime or plant.name in _discovered()):
        raise ValueError(f"plant {plant.name!r} is already registered")
    _runtime[plant.name] = plant
    return plant


def unregister_plant(name: str) -> None:
    """Remove a plant added by :func:`register_plant`.

    Parameters
    ----------
    name : str
        The plant's name; nothing happens when no plant was registered at run time under it
        (an entry point's plant stays).
    """
    _runtime.pop(name, None)
