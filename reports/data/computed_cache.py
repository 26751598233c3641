"""Numbers a report section computes itself, kept once per version of the code that makes them.

Some sections simulate on their own, independently of any results folder (the super-twisting
certificate and sample-period sweep, :mod:`reports.sections.super_twisting`). Their numbers are
deterministic, so :func:`cached_numbers` keeps them in a JSON file keyed by a fingerprint of
everything that makes them: the source of every module the controller's runs reach
(:func:`study.store.fingerprint.code_hashes`), of the named report modules, the versions of the
numeric packages and any extra parts. :func:`function_code` derives the report modules and
values a compute function's numbers come from (the function itself names them), so that no hand
list of modules can leave one out. A changed key, a file that does not parse or one whose
key differs is computed again. JSON keeps every float exactly (it writes the shortest
representation that reads back to the same double), and ±inf and NaN too. The file is
``$XDG_CACHE_HOME/afsmc-study/<name>/<key[:32]>.json``, named by the first 32 hex digits of
the key (the whole key is inside it and checked); an unset, empty or relative
``XDG_CACHE_HOME`` means ``~/.cache``, as the XDG base-directory specification says.
``AFSMC_STUDY_NO_CACHE`` turns the cache off when it is ``1``, ``true``, ``yes`` or ``on``
and leaves it on when it is unset, empty, ``0``, ``false``, ``no`` or ``off`` (any case);
another value is a :class:`~study.errors.UsageError` naming it (:func:`cache_disabled`).

The key says what made the numbers, not what they are: the file also holds the SHA-256 of the
value's canonical JSON (sorted keys), written with it and checked when it is read. A file
whose value no longer matches it is computed again with one :class:`CacheContentWarning`
naming it; its numbers are never shown.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import json
import os
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import CodeType, FunctionType, ModuleType
from typing import Any

from afsmc.controller import Controller
from study.errors import UsageError
from study.store.fingerprint import NUMERIC_PACKAGES, PROJECT_PACKAGES, code_hashes, module_closure
from study.store.folder import write_bytes_atomic
from study.store.provenance import package_version

__all__ = [
    "NO_CACHE_OFF",
    "NO_CACHE_ON",
    "NO_CACHE_VARIABLE",
    "CacheContentWarning",
    "FunctionCode",
    "cache_disabled",
    "cache_folder",
    "cached_numbers",
    "computed_key",
    "function_code",
    "value_sha256",
]

NO_CACHE_VARIABLE = "AFSMC_STUDY_NO_CACHE"
"""The environment variable that turns the report's caches off."""
NO_CACHE_ON = ("1", "true", "yes", "on")
"""Values of :data:`NO_CACHE_VARIABLE` that turn the caches off (compared in lower case)."""
NO_CACHE_OFF = ("", "0", "false", "no", "off")
"""Values of :data:`NO_CACHE_VARIABLE` that leave the caches on (unset does too)."""


class CacheContentWarning(UserWarning):
    """A cache entry whose content differs from the hash written with it (recomputed)."""


def value_sha256(value: Any) -> str:
    """SHA-256 of ``value``'s canonical JSON (sorted keys, the floats' shortest repr).

    Parameters
    ----------
    value : Any
        A JSON-serialisable value.

    Returns
    -------
    str
        The hexadecimal digest (64 characters).
    """
    return hashlib.sha256(json.dumps(value, sort_keys=True).encode()).hexdigest()


@dataclass(frozen=True)
class FunctionCode:
    """What a compute function's numbers come from, as :func:`function_code` finds it.

    Attributes
    ----------
    modules : tuple of str
        Module names, sorted: the function's own module and the module closure of every own
        module a function, class or module it names comes from.
    values : dict
        Name → JSON text of every immutable plain value (number, string, tuple of them…) the
        function names, wherever it is defined.
    """

    modules: tuple[str, ...]
    values: dict[str, str] = field(default_factory=dict)


_PLAIN = (int, float, complex, str, bytes, bool, type(None))


def _is_plain(value: Any) -> bool:
    """Whether ``value`` is an immutable plain value: a scalar, or a tuple or frozenset of them."""
    if isinstance(value, (tuple, frozenset)):
        return all(_is_plain(item) for item in value)
    return isinstance(value, _PLAIN)


def _codes(code: CodeType) -> Iterator[CodeType]:
    """``code`` and every code object nested in it (inner functions, lambdas, comprehensions)."""
    yield code
    for const in code.co_consts:
        if isinstance(const, CodeType):
            yield from _codes(const)


def _module_of(value: Any) -> str | None:
    """The module a module, function, class or other callable (a numba dispatcher keeps its
    Python function's) comes from; None for a value."""
    if isinstance(value, ModuleType):
        return value.__name__
    name = getattr(value, "__module__", None) if callable(value) else None
    return name if isinstance(name, str) else None


def function_code(function: Callable[..., Any]) -> FunctionCode:
    """The modules and values whose code or constants make ``function``'s result.

    Derived from the function, not listed: its own module (where it is defined, with the
    constants and arguments it passes), then every name its code (and the code of every
    function nested in it) reads from its globals or its closure. A name bound to a function,
    class or module adds that module's closure (:func:`study.store.fingerprint.module_closure`)
    when it is own code (a project package, or the package of ``function``'s own module);
    a name bound to an immutable plain value (a number, a string, a tuple of them) adds the
    value, so that a constant imported from another module is part of the key too. A
    mutable value (a list, a dict) is state, not a constant: it is left out, and so is what
    the function reaches only through it.

    Parameters
    ----------
    function : function
        A Python function (a nested one too).

    Returns
    -------
    FunctionCode
        Its modules (sorted) and plain values (by name).

    Raises
    ------
    TypeError
        If ``function`` is not a Python function (a ``functools.partial``, a builtin, an
        object with ``__call__``): its code cannot be read.
    """
    if not isinstance(function, FunctionType):
        raise TypeError(
            f"function_code: expected a Python function (def or lambda), got {function!r} "
            f"of type {type(function).__name__}"
        )
    own = function.__module__
    tops = {*PROJECT_PACKAGES, own.split(".")[0]}
    scope = dict(function.__globals__)
    for name, cell in zip(function.__code__.co_freevars, function.__closure__ or (), strict=True):
        with contextlib.suppress(ValueError):  # a cell not yet bound
            scope[name] = cell.cell_contents
    roots: set[str] = set()
    values: dict[str, str] = {}
    for code in _codes(function.__code__):
        for name in (*code.co_names, *code.co_freevars):
            if name not in scope:
                continue
            value = scope[name]
            module = _module_of(value)
            if module is not None:
                if module != own and module.split(".")[0] in tops:
                    roots.add(module)
            elif _is_plain(value):
                values[name] = json.dumps(value, default=repr)
    closure = module_closure(tuple(sorted(roots))) if roots else ()
    return FunctionCode(tuple(sorted({own, *closure})), dict(sorted(values.items())))


def _source_sha256(name: str) -> str:
    """SHA-256 of module ``name``'s source file (imported if it is not yet)."""
    module = importlib.import_module(name)
    return hashlib.sha256(Path(str(module.__file__)).read_bytes()).hexdigest()


def computed_key(
    controllers: Sequence[Controller],
    modules: Sequence[str],
    extra: Mapping[str, Any],
    functions: Sequence[Callable[..., Any]] = (),
) -> str:
    """SHA-256 of what makes the numbers: code, package versions and ``extra``.

    Parameters
    ----------
    controllers : sequence of Controller
        Controllers whose runs make the numbers (their module closures are hashed).
    modules : sequence of str
        Further modules whose source makes them, e.g. the report module.
    extra : mapping
        Anything else the numbers depend on (JSON-serialisable).
    functions : sequence of function, optional
        The functions that compute them: the modules and values of :func:`function_code`
        of each are part of the key.

    Returns
    -------
    str
        The hexadecimal digest (64 characters) of the modules' source hashes (this module's
        too), the functions' code and values, the numeric packages' versions and ``extra``.
    """
    code: dict[str, str] = {}
    for controller in controllers:
        code.update(code_hashes(controller))
    found = [function_code(function) for function in functions]
    names = {*modules, *(name for f in found for name in f.modules), __name__}
    for name in sorted(names):  # this module among them: its layout makes the file
        code[name] = _source_sha256(name)
    parts: dict[str, Any] = {
        "code": code,
        "packages": {name: package_version(name) for name in NUMERIC_PACKAGES},
        "extra": extra,
    }
    if found:  # absent without functions: the keys made before functions were hashed hold
        parts["values"] = [f.values for f in found]
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


def cache_disabled() -> bool:
    """Whether :data:`NO_CACHE_VARIABLE` turns the caches off (module docstring).

    Returns
    -------
    bool
        True for a value of :data:`NO_CACHE_ON`, False when it is unset or one of
        :data:`NO_CACHE_OFF` (compared in lower case, surrounding blanks ignored).

    Raises
    ------
    UsageError
        For any other value, naming the variable, the value and the values expected.
    """
    value = os.environ.get(NO_CACHE_VARIABLE, "")
    word = value.strip().lower()
    if word in NO_CACHE_ON:
        return True
    if word in NO_CACHE_OFF:
        return False
    raise UsageError(
        f"{NO_CACHE_VARIABLE}: got {value!r}, expected one of {', '.join(NO_CACHE_ON)} (cache "
        f"off), or unset, empty or one of {', '.join(v for v in NO_CACHE_OFF if v)} (cache on)"
    )


def cache_folder(name: str) -> Path:
    """``$XDG_CACHE_HOME/afsmc-study/<name>`` (default ``~/.cache``): one folder per kind.

    Parameters
    ----------
    name : str
        The kind of numbers (a folder name).

    Returns
    -------
    Path
        The folder (not created here); ``~/.cache/afsmc-study/<name>`` when ``XDG_CACHE_HOME``
        is unset, empty or a relative path (the XDG specification ignores those).
    """
    xdg = Path(os.environ.get("XDG_CACHE_HOME", ""))
    base = xdg if xdg.is_absolute() else Path.home() / ".cache"
    return base / "afsmc-study" / name


def _file(name: str, key: str) -> Path:
    return cache_folder(name) / f"{key[:32]}.json"


def cached_numbers(name: str, key: str, compute: Callable[[], Any]) -> Any:
    """The JSON-serialisable value ``compute()`` returns: read back when the key is current.

    Parameters
    ----------
    name : str
        The cache's folder (one per kind of numbers).
    key : str
        :func:`computed_key` of what makes them.
    compute : callable
        Returns the value (lists, dicts, str, float, int, bool, None); called only when no
        current copy reads back.

    Returns
    -------
    Any
        The value, equal to what ``compute`` returns (tuples come back as lists).

    Raises
    ------
    UsageError
        If ``AFSMC_STUDY_NO_CACHE`` holds a value :func:`cache_disabled` does not know.
    """
    if cache_disabled():
        return compute()
    path = _file(name, key)
    with contextlib.suppress(OSError, ValueError, KeyError, TypeError, AttributeError):
        stored = json.loads(path.read_text(encoding="utf-8"))
        if stored["key"] == key:
            if stored.get("sha256") == value_sha256(stored["value"]):
                return stored["value"]
            warnings.warn(
                f"{path}: cached numbers differ from the SHA-256 stored with them (edited "
                "after they were written); computed again, not shown",
                CacheContentWarning,
                stacklevel=2,
            )
    value = json.loads(json.dumps(compute()))  # as it reads back: tuples as lists, keys str
    text = json.dumps({"key": key, "value": value, "sha256": value_sha256(value)})
    with contextlib.suppress(OSError):  # a read-only home: the report is built all the same
        path.parent.mkdir(parents=True, exist_ok=True)
        write_bytes_atomic(path, text.encode("utf-8"))
    return json.loads(text)["value"]
