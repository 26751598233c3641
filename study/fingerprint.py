"""The fingerprint of a run: everything that made its numbers, hashed, with its parts kept.

A stored result is reused only when its fingerprint equals the one the current code and config
would give it. The parts (kept beside the hash so a rerun can say what changed):

``spec``
    The run id: the hash of the run's canonical resolved spec (:mod:`study.scenarios`).
``controller``
    The controller as built: :meth:`~afsmc.controller.Controller.describe`, the header of its
    packed vector by field name, and the SHA-256 of its packed ``parameters()`` vector (so a
    changed default shows even if the config did not change).
``code``
    SHA-256 of the source of every project module that computes the run: the controller's
    class and kernel modules and the project modules they reach through their globals
    (transitively; a plugin controller's own module is found the same way), the plant modules
    (``afsmc/plant.py``, ``afsmc/*plant*.py``), :mod:`study.simulator` and
    :mod:`study.metrics` with what they reach.
``packages``
    Versions of the packages that affect numbers (:data:`NUMERIC_PACKAGES`).

The run id stays the hash of the spec only, so resume and reports find a run by its id; the
fingerprint decides whether the stored result for that id is still current.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import inspect
import json
import sys
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from afsmc.controller import Controller
from study.manifest_record import json_safe
from study.provenance import package_version

__all__ = [
    "FORMAT_VERSION",
    "NUMERIC_PACKAGES",
    "PROJECT_PACKAGES",
    "code_hashes",
    "controller_part",
    "controller_parts",
    "describe_change",
    "fingerprint",
    "module_closure",
    "run_parts",
]

FORMAT_VERSION = 1
"""Version of the parts' layout (a new layout recomputes everything once)."""
NUMERIC_PACKAGES = ("numpy", "scipy", "numba", "control")
"""Packages whose version can change a result's numbers."""
PROJECT_PACKAGES = ("afsmc", "baselines", "study")
"""Top-level packages whose modules are hashed when a run reaches them."""
_ENGINE = ("study.simulator", "study.metrics")


def _module_of(value: Any) -> str | None:
    if isinstance(value, ModuleType):
        return value.__name__
    name = getattr(value, "__module__", None)
    if name is None:  # a numba dispatcher keeps its Python function
        name = getattr(getattr(value, "py_func", None), "__module__", None)
    return name if isinstance(name, str) else None


def _is_project(name: str, roots: frozenset[str]) -> bool:
    return name.split(".")[0] in PROJECT_PACKAGES or name in roots


def module_closure(roots: tuple[str, ...]) -> tuple[str, ...]:
    """Every project module reachable from ``roots`` through module globals, sorted.

    Parameters
    ----------
    roots : tuple of str
        Module names to start from (always included, even outside :data:`PROJECT_PACKAGES`,
        so that a plugin's module is part of its runs' code).

    Returns
    -------
    tuple of str
        Module names (packages' ``__init__`` included only when reached as a module object).
    """
    keep = frozenset(roots)
    for root in roots:
        importlib.import_module(root)
    seen: set[str] = set()
    stack = list(roots)
    while stack:
        name = stack.pop()
        if name in seen or name not in sys.modules:
            continue
        seen.add(name)
        for value in vars(sys.modules[name]).values():
            target = _module_of(value)
            if target and target not in seen and _is_project(target, keep):
                stack.append(target)
    return tuple(sorted(seen))


@functools.cache
def _source_sha256(module_name: str) -> str:
    module = sys.modules[module_name]
    file = getattr(module, "__file__", None)
    if file is None:
        return hashlib.sha256(module_name.encode()).hexdigest()
    return hashlib.sha256(Path(file).read_bytes()).hexdigest()


def _plant_modules() -> tuple[str, ...]:
    import afsmc.plant

    folder = Path(afsmc.plant.__file__).parent
    return tuple(sorted(f"afsmc.{path.stem}" for path in folder.glob("*plant*.py")))


def code_hashes(controller: Controller) -> dict[str, str]:
    """SHA-256 of the source of every module that computes a run of ``controller``.

    Returns
    -------
    dict
        Module name → SHA-256 of its file, sorted by name.
    """
    kernel = getattr(type(controller), "kernel", None)
    roots = {type(controller).__module__, *_ENGINE, *_plant_modules()}
    kernel_module = _module_of(kernel) if kernel is not None else None
    if kernel_module:
        roots.add(kernel_module)
    for base in inspect.getmro(type(controller)):
        if base.__module__ != "builtins" and base.__module__ != "abc":
            roots.add(base.__module__)
    return {name: _source_sha256(name) for name in module_closure(tuple(sorted(roots)))}


def controller_part(controller: Controller) -> dict[str, Any]:
    """The controller as built: its description, its packed header by name, the vector's hash.

    ``information`` is what the controller declares it is given
    (:meth:`~afsmc.controller.Controller.information`; None when it declares nothing).

    ``packed`` is :meth:`~afsmc.controller.Controller.packed_header` (the values the kernel
    reads, e.g. an LQR's gain; None for a controller without a declared layout).
    """
    packed = np.ascontiguousarray(controller.parameters(), dtype=np.float64)
    header = getattr(controller, "packed_header", None)
    declared = getattr(controller, "information", None)
    information = declared() if callable(declared) else None
    return {
        "describe": json_safe(controller.describe()),  # in describe()'s order; hashed sorted
        "packed": json_safe(header()) if callable(header) else None,
        "parameters_sha256": hashlib.sha256(packed.tobytes()).hexdigest(),
        "information": information.as_dict() if information is not None else None,
    }


def controller_parts(controller: Controller) -> dict[str, Any]:
    """The fingerprint parts every run of ``controller`` shares (all but ``spec``).

    Computing them walks the module closure and reads package metadata (milliseconds), so a
    study computes them once per distinct controller and adds each run's ``spec``
    (:func:`run_parts`).
    """
    return {
        "v": FORMAT_VERSION,
        "controller": controller_part(controller),
        "code": code_hashes(controller),
        "packages": {name: package_version(name) for name in NUMERIC_PACKAGES},
    }


def run_parts(
    run_id: str, controller: Controller, shared: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """The fingerprint parts of one run (see the module docstring).

    Parameters
    ----------
    run_id : str
        The run's id (its ``spec`` part).
    controller : Controller
        The run's controller, as built.
    shared : mapping, optional
        ``controller_parts(controller)`` if already computed (it is not recomputed).

    Returns
    -------
    dict
        The parts, ``spec`` among them.
    """
    base = controller_parts(controller) if shared is None else shared
    return {**base, "spec": run_id}


def fingerprint(parts: Mapping[str, Any]) -> str:
    """SHA-256 of the canonical JSON of ``parts``."""
    text = json.dumps(parts, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def describe_change(label: str, old: Mapping[str, Any] | None, new: Mapping[str, Any]) -> str:
    """Why a stored result of controller ``label`` is stale, in a few words.

    Parameters
    ----------
    label : str
        The controller's label in the study.
    old : mapping or None
        The stored parts (None: the stored file has none, e.g. an older format).
    new : mapping
        The current parts.

    Returns
    -------
    str
        E.g. ``"code of fsmc changed (baselines.fuzzy_smc)"``.
    """
    if not old or old.get("v") != new.get("v"):
        return "stored in an older format"
    reasons = []
    old_code, new_code = old.get("code", {}), new.get("code", {})
    changed = sorted(
        name for name in set(old_code) | set(new_code) if old_code.get(name) != new_code.get(name)
    )
    if changed:
        reasons.append(f"code of {label} changed ({', '.join(changed)})")
    if old.get("controller") != new.get("controller"):
        reasons.append(f"parameters of {label} changed")
    if old.get("packages") != new.get("packages"):
        diff = sorted(
            k for k in new["packages"] if old.get("packages", {}).get(k) != new["packages"][k]
        )
        reasons.append(f"package versions changed ({', '.join(diff)})")
    if old.get("spec") != new.get("spec"):
        reasons.append("spec changed")
    return "; ".join(reasons) or "fingerprint changed"
