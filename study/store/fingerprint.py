"""The fingerprint of a run: everything that made its numbers, hashed, with its parts kept.

A stored result is reused only when its fingerprint equals the one the current code and config
would give it. The parts (kept beside the hash so a rerun can say what changed):

``spec``
    The run id: the hash of the run's canonical resolved spec (:mod:`study.design.scenarios`).
``controller``
    The controller as built: :meth:`~afsmc.controller.Controller.describe`, the header of its
    packed vector by field name, and the SHA-256 of its packed ``parameters()`` vector (so a
    changed default shows even if the config did not change).
``code``
    SHA-256 of the source of every module whose code can change a stored number (the rule
    below), by module name.
``packages``
    Versions of the packages that affect numbers (:data:`NUMERIC_PACKAGES`).
``plant``
    The run's plant (:func:`plant_part`): its declaration's values (states, parameters, bounds,
    reference, ranges…) and the SHA-256 of every module its declaration, dynamics and f, G
    come from, with their closure (a plugin plant's own modules among them: plants are found
    through entry points, so the run path does not import them).

Which modules are hashed (:func:`code_hashes`) is derived, never listed: it is the module
closure (:func:`module_closure`) of the run path, :data:`RUN_PATH` (the module that executes
one run in a worker: it resolves the scenario, builds the controller, simulates, computes the
metrics and encodes the series, so the closure holds :mod:`study.design.scenarios`,
:mod:`study.sim.simulator`, :mod:`study.sim.metrics`, :mod:`study.sim.series`, the plant and the
config code the spec is resolved with), together with the closure of the run's controller: its
class, the classes it derives from and its kernel's module (a plugin's own module among them). The
closure follows, from each module, every module it imports (``import`` statements read from its
source, those inside functions included) and every module its globals come from, transitively,
within *own* code: the project's packages (:data:`PROJECT_PACKAGES`), the top-level packages of the
roots, and any module that is neither in the standard library nor part of an installed distribution
(a plugin's helper module beside it). Third-party packages are outside (their versions are the
``packages`` part), and so is what the run path does not import: the command line
(:mod:`afsmc_study`), the reports (:mod:`reports`), and the code that only carries a finished row
and series bytes to the folder (:mod:`study.run.backends`, :mod:`study.run.runner`,
:mod:`study.store.folder`). The registry (:mod:`afsmc.registry`) finds controllers through entry
points, without importing them, so a run's code holds its own controller's modules and no other
controller's.

A plugin's package is hashed whole (:func:`package_hashes`): when the closure holds a module
of a package outside the project's (:data:`PROJECT_PACKAGES`) and outside the standard library,
every ``.py`` file of that top-level package is hashed, read afresh each time, whether or not an
``import`` statement reaches it (a helper chosen by name, a module its factory alone imports). The
project's own modules stay hashed by closure, so a built-in's runs do not depend on every file of
the project. A plugin package of more than :data:`MAX_PACKAGE_FILES` files or
:data:`MAX_PACKAGE_BYTES` bytes is refused (:class:`PackageTooLargeError`) rather than half
hashed.

The run id stays the hash of the spec only, so resume and reports find a run by its id; the
fingerprint decides whether the stored result for that id is still current.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
import importlib.util
import inspect
import json
import site
import sys
import sysconfig
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from afsmc.controller import Controller
from study.store.manifest_record import json_safe
from study.store.provenance import package_version

__all__ = [
    "FORMAT_VERSION",
    "MAX_PACKAGE_BYTES",
    "MAX_PACKAGE_FILES",
    "NUMERIC_PACKAGES",
    "PROJECT_PACKAGES",
    "RUN_PATH",
    "PackageTooLargeError",
    "PartsMemo",
    "code_hashes",
    "controller_part",
    "controller_parts",
    "describe_change",
    "fingerprint",
    "module_closure",
    "package_hashes",
    "plant_part",
    "run_parts",
]

FORMAT_VERSION = 1
"""Version of the parts' layout (a new layout recomputes everything once)."""
NUMERIC_PACKAGES = ("numpy", "scipy", "numba", "control")
"""Packages whose version can change a result's numbers."""
PROJECT_PACKAGES = ("afsmc", "baselines", "study")
"""Top-level packages of the project (own code: hashed when a run reaches them)."""
RUN_PATH = ("study.run.execution",)
"""The modules that execute a run: the roots of every run's code closure."""
MAX_PACKAGE_FILES = 2000
"""Most ``.py`` files a plugin's package may have (:func:`package_hashes` refuses more)."""
MAX_PACKAGE_BYTES = 64 * 1024 * 1024
"""Most bytes of source a plugin's package may have (:func:`package_hashes` refuses more)."""


class PackageTooLargeError(ValueError):
    """A plugin's package is too large to hash whole (:data:`MAX_PACKAGE_FILES`,
    :data:`MAX_PACKAGE_BYTES`)."""


def _module_of(value: Any) -> str | None:
    if isinstance(value, ModuleType):
        return value.__name__
    name = getattr(value, "__module__", None)
    if name is None:  # a numba dispatcher keeps its Python function
        name = getattr(getattr(value, "py_func", None), "__module__", None)
    return name if isinstance(name, str) else None


@functools.cache
def _installed_folders() -> tuple[Path, ...]:
    """The folders installed distributions and the standard library live in."""
    names = ("stdlib", "platstdlib", "purelib", "platlib")
    folders = {sysconfig.get_paths()[key] for key in names}
    folders.update(site.getsitepackages())
    folders.add(site.getusersitepackages())
    return tuple(Path(folder).resolve() for folder in sorted(folders))


def _is_own(name: str, tops: frozenset[str]) -> bool:
    """Whether module ``name`` is own code: the project's, a root's package, or local source.

    Local source is a module whose top-level package has a file outside the standard library
    and the folders distributions are installed in (a plugin's helper module beside it).
    """
    top = name.split(".")[0]
    if top in PROJECT_PACKAGES or top in tops:
        return True
    if top in sys.stdlib_module_names or top in sys.builtin_module_names or top == "__main__":
        return False
    file = _module_file(top)
    if file is None:
        return False
    resolved = file.resolve()
    return not any(resolved.is_relative_to(folder) for folder in _installed_folders())


def _module_file(name: str) -> Path | None:
    """The source file of module ``name`` (None: no file, or it cannot be found)."""
    module = sys.modules.get(name)
    file = getattr(module, "__file__", None) if module is not None else None
    if file is None and module is None:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):  # a parent that fails to import, a bad name
            return None
        file = spec.origin if spec is not None and spec.has_location else None
    return Path(file) if file else None


def _read_source(name: str) -> bytes | None:
    """The bytes of module ``name``'s source file (None when it has none)."""
    file = _module_file(name)
    if file is None or file.suffix != ".py":
        return None
    try:
        return file.read_bytes()
    except OSError:
        return None


def _exists(name: str) -> bool:
    if name in sys.modules:
        return True
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def _package_of(name: str) -> str:
    """The package a relative import in module ``name`` is relative to."""
    module = sys.modules.get(name)
    package = getattr(module, "__package__", None) if module is not None else None
    if package is not None:
        return str(package)
    file = _module_file(name)
    is_package = file is not None and file.name == "__init__.py"
    return name if is_package else name.rpartition(".")[0]


def _statements(body: list[ast.stmt]) -> Iterator[ast.stmt]:
    """Every statement in ``body`` and in the blocks nested in it (expressions skipped)."""
    for node in body:
        yield node
        for attribute in ("body", "orelse", "finalbody", "handlers", "cases"):
            block = getattr(node, attribute, None)
            if isinstance(block, list):
                yield from _statements(block)


@functools.cache
def _imports_in(name: str, source_sha256: str) -> tuple[tuple[str, str], ...]:
    """What the ``import`` statements of module ``name`` name (those in functions too).

    Each is ``(module, fallback)``: ``from a import b`` is module ``a.b`` if that is a module,
    else ``a``; ``import a.b`` is ``a.b``. ``source_sha256`` keys the cache, so an edited
    file is read again.
    """
    source = _read_source(name)
    if source is None:
        return ()
    try:
        tree = ast.parse(source)
    except SyntaxError:  # it cannot run either; its hash is what matters
        return ()
    found: list[tuple[str, str]] = []
    for node in _statements(tree.body):
        if isinstance(node, ast.Import):
            found.extend((alias.name, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                package = _package_of(name).split(".")
                parent = package[: len(package) - node.level + 1]
                base = ".".join([*parent, *([base] if base else [])])
            for alias in node.names:
                if alias.name == "*" or not base:
                    found.append((base or alias.name, base or alias.name))
                else:
                    found.append((f"{base}.{alias.name}", base))
    return tuple(dict.fromkeys(found))


def _reached(name: str, tops: frozenset[str]) -> list[str]:
    """The own modules module ``name`` imports or takes globals from."""
    targets = []
    for candidate, fallback in _imports_in(name, _source_sha256(name)):
        if _is_own(fallback, tops):
            targets.append(candidate if _exists(candidate) else fallback)
    module = sys.modules.get(name)
    if module is not None:
        for value in list(vars(module).values()):
            target = _module_of(value)
            if target and _is_own(target, tops):
                targets.append(target)
    return [target for target in targets if _exists(target)]


def module_closure(roots: tuple[str, ...]) -> tuple[str, ...]:
    """Every own module reachable from ``roots`` through imports and module globals, sorted.

    Parameters
    ----------
    roots : tuple of str
        Module names to start from (always included; the top-level packages they belong to
        count as own code, so that a plugin's package is part of its runs' code).

    Returns
    -------
    tuple of str
        Module names: the roots, and every own module (see the module docstring) that one
        of them imports (an ``import`` statement anywhere in its source) or holds a global
        of, transitively. A package's ``__init__`` is included when it is imported as such
        (``import a``, ``from a import name`` of a name that is not a submodule).
    """
    for root in roots:
        importlib.import_module(root)
    tops = frozenset(root.split(".")[0] for root in roots if root != "__main__")
    seen: set[str] = set()
    stack = list(roots)
    while stack:
        name = stack.pop()
        if name in seen:
            continue
        seen.add(name)
        stack.extend(target for target in _reached(name, tops) if target not in seen)
    return tuple(sorted(seen))


@functools.cache
def _source_sha256(module_name: str) -> str:
    source = _read_source(module_name)
    if source is None:
        return hashlib.sha256(module_name.encode()).hexdigest()
    return hashlib.sha256(source).hexdigest()


def _package_folders(top: str) -> tuple[Path, ...]:
    """The folders of top-level package ``top`` (none: a single module, or not found)."""
    module = sys.modules.get(top)
    locations = getattr(module, "__path__", None) if module is not None else None
    if locations is None and module is None:
        try:
            spec = importlib.util.find_spec(top)
        except (ImportError, ValueError):
            return ()
        locations = spec.submodule_search_locations if spec is not None else None
    return tuple(dict.fromkeys(Path(folder).resolve() for folder in locations or ()))


def package_hashes(top: str) -> dict[str, str]:
    """SHA-256 of every ``.py`` file of top-level package ``top``, by module name.

    The files are read afresh on every call (no cache), walked in the order of their path
    relative to the package's folder (each folder of a namespace package in turn; a module
    name found twice keeps its first file), ``__pycache__`` skipped.

    Parameters
    ----------
    top : str
        A top-level package's name (a single module, or one not found, gives ``{}``).

    Returns
    -------
    dict
        Module name (``top.sub.module``; a package's ``__init__.py`` is the package's name)
        → SHA-256 of its file, sorted by name.

    Raises
    ------
    PackageTooLargeError
        If the package has more than :data:`MAX_PACKAGE_FILES` files or more than
        :data:`MAX_PACKAGE_BYTES` bytes of them.
    """
    hashes: dict[str, str] = {}
    n_files = n_bytes = 0
    for folder in _package_folders(top):
        files = sorted(
            (file.relative_to(folder), file)
            for file in folder.rglob("*.py")
            if "__pycache__" not in file.relative_to(folder).parts
        )
        for relative, file in files:
            n_files += 1
            if n_files > MAX_PACKAGE_FILES:
                raise PackageTooLargeError(
                    f"package {top!r} ({folder}) has more than {MAX_PACKAGE_FILES} .py files: "
                    "a plugin's fingerprint hashes its whole package; split it, or keep the "
                    "plugin in a package of its own"
                )
            data = file.read_bytes()
            n_bytes += len(data)
            if n_bytes > MAX_PACKAGE_BYTES:
                raise PackageTooLargeError(
                    f"package {top!r} ({folder}) has more than {MAX_PACKAGE_BYTES} bytes of "
                    "source: a plugin's fingerprint hashes its whole package; split it, or keep "
                    "the plugin in a package of its own"
                )
            parts = [top, *relative.with_suffix("").parts]
            if parts[-1] == "__init__":
                parts.pop()
            hashes.setdefault(".".join(parts), hashlib.sha256(data).hexdigest())
    return dict(sorted(hashes.items()))


def _hashes_of(closure: tuple[str, ...]) -> dict[str, str]:
    """Module → SHA-256 for ``closure``, every plugin package in it hashed whole."""
    hashes = {name: _source_sha256(name) for name in closure}
    tops = sorted({name.split(".")[0] for name in closure} - {*PROJECT_PACKAGES, "__main__"})
    for top in tops:
        if top not in sys.stdlib_module_names and top not in sys.builtin_module_names:
            hashes.update(package_hashes(top))
    return dict(sorted(hashes.items()))


def _code_roots(controller: Controller) -> tuple[str, ...]:
    """The modules whose closure computes a run of ``controller``, sorted: :data:`RUN_PATH`,
    the controller's class, its bases and its kernel's module."""
    kernel = getattr(type(controller), "kernel", None)
    roots = {type(controller).__module__, *RUN_PATH}
    kernel_module = _module_of(kernel) if kernel is not None else None
    if kernel_module:
        roots.add(kernel_module)
    for base in inspect.getmro(type(controller)):
        if base.__module__ != "builtins" and base.__module__ != "abc":
            roots.add(base.__module__)
    return tuple(sorted(roots))


def code_hashes(
    controller: Controller, memo: dict[tuple[str, ...], dict[str, str]] | None = None
) -> dict[str, str]:
    """SHA-256 of the source of every module that computes a run of ``controller``.

    The modules are the closure of :data:`RUN_PATH` and of the controller's class, its
    bases and its kernel's module, with every file of a plugin's package in it
    (:func:`package_hashes`; the rule is in the module docstring).

    Parameters
    ----------
    controller : Controller
        The controller, as built.
    memo : dict, optional
        Hashes already computed, by the roots of their closure (the closure is walked once
        per distinct roots; a study's controllers of one class share it). Keep one only as
        long as no source file changes (one study).

    Returns
    -------
    dict
        Module name → SHA-256 of its file, sorted by name.
    """
    roots = _code_roots(controller)
    if memo is not None and roots in memo:
        return dict(memo[roots])
    hashes = _hashes_of(module_closure(roots))
    if memo is not None:
        memo[roots] = dict(hashes)
    return hashes


def controller_part(controller: Controller) -> dict[str, Any]:
    """The controller as built: its description, its packed header by name, the vector's hash.

    ``information`` is what the controller declares it is given
    (:meth:`~afsmc.controller.Controller.information`; None when it declares nothing).

    ``packed`` is :meth:`~afsmc.controller.Controller.packed_header` (the values the kernel
    reads, e.g. an LQR's gain; None for a controller without a declared layout).

    Parameters
    ----------
    controller : Controller
        The controller, as built.

    Returns
    -------
    dict
        ``describe`` (:meth:`~afsmc.controller.Controller.describe`, as plain values),
        ``packed``, ``parameters_sha256`` (SHA-256, hex, of the packed parameter vector as
        float64) and ``information``.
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


@dataclass
class PartsMemo:
    """What :func:`controller_parts` computes once per study rather than per controller.

    Attributes
    ----------
    code : dict
        :func:`code_hashes` by the roots of their closure (one walk per controller class).
    packages : dict or None
        The versions of :data:`NUMERIC_PACKAGES` (read once).
    """

    code: dict[tuple[str, ...], dict[str, str]] = field(default_factory=dict)
    packages: dict[str, str | None] | None = None


def controller_parts(controller: Controller, memo: PartsMemo | None = None) -> dict[str, Any]:
    """The fingerprint parts every run of ``controller`` shares (all but ``spec``).

    Computing them walks the module closure and reads package metadata (tens of
    milliseconds), so a study computes them once per distinct controller and adds each run's
    ``spec`` (:func:`run_parts`); with a ``memo`` the closure is walked once per controller
    class and the package versions are read once (a study of 2,000 entries of one controller
    walks it once, not 2,000 times).

    Parameters
    ----------
    controller : Controller
        The controller, as built.
    memo : PartsMemo, optional
        The parts already computed in this study (filled as they are computed).

    Returns
    -------
    dict
        ``v``, ``controller``, ``code`` and ``packages``.
    """
    if memo is None:
        memo = PartsMemo()
    if memo.packages is None:
        memo.packages = {name: package_version(name) for name in NUMERIC_PACKAGES}
    return {
        "v": FORMAT_VERSION,
        "controller": controller_part(controller),
        "code": code_hashes(controller, memo.code),
        "packages": dict(memo.packages),
    }


def plant_part(name: str) -> dict[str, Any]:
    """The fingerprint part of plant ``name``: its declaration and its code.

    Parameters
    ----------
    name : str
        A registered plant.

    Returns
    -------
    dict
        ``declaration`` (every field but the functions, as plain values) and ``code`` (module →
        SHA-256, the closure of the modules of the declaration, its derivative, its f and G
        and its packing, with every file of a plugin plant's package).
    """
    from afsmc.plants.registry import get_plant, plant_module

    plant = get_plant(name)
    declaration = {
        key: json_safe(getattr(plant, key))
        for key in plant.__dataclass_fields__
        if key not in ("derivative", "drift_and_gain", "pack")
    }
    roots = {plant_module(name)}
    for function in (plant.derivative, plant.drift_and_gain, plant.pack):
        module = _module_of(function)
        if module:
            roots.add(module)
    code = _hashes_of(module_closure(tuple(sorted(r for r in roots if r))))
    return {"declaration": declaration, "code": code}


def run_parts(
    run_id: str,
    controller: Controller,
    shared: Mapping[str, Any] | None = None,
    plant: str | None = None,
    plants: dict[str, dict[str, Any]] | None = None,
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
    plant : str, optional
        The run's plant (its ``plant`` part, :func:`plant_part`); None: no plant part.
    plants : dict, optional
        Plant parts already computed, by plant name; the run's is added when missing.

    Returns
    -------
    dict
        The parts, ``spec`` among them.
    """
    base = controller_parts(controller) if shared is None else shared
    parts = {**base, "spec": run_id}
    if plant is not None:
        known = plants if plants is not None else {}
        if plant not in known:
            known[plant] = plant_part(plant)
        parts["plant"] = known[plant]
    return parts


def fingerprint(parts: Mapping[str, Any]) -> str:
    """SHA-256 of the canonical JSON of ``parts``.

    Parameters
    ----------
    parts : mapping
        A run's fingerprint parts (:func:`run_parts`).

    Returns
    -------
    str
        The SHA-256 (hex) of their JSON with sorted keys and compact separators (a value JSON
        cannot represent is written as its ``str``).
    """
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
    old_plant, new_plant = old.get("plant") or {}, new.get("plant") or {}
    if old_plant != new_plant:
        modules = sorted(
            name
            for name in set(old_plant.get("code", {})) | set(new_plant.get("code", {}))
            if old_plant.get("code", {}).get(name) != new_plant.get("code", {}).get(name)
        )
        what = f"code ({', '.join(modules)})" if modules else "declaration"
        reasons.append(f"plant {what} changed")
    return "; ".join(reasons) or "fingerprint changed"
