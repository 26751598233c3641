"""numpydoc validation of every public function and class (each module's ``__all__``).

The checks enforced are those every public docstring meets (:data:`CHECKS`): a docstring at all
(GL08), a one-line summary ending in a period (SS01, SS03, SS04), no parameter documented that
the signature does not have (PR02), well-formed parameter and return entries (PR06, PR09, PR10,
RT02, RT05) and sections (GL01, GL03, GL05–GL07, GL09, GL10, SA02–SA04), every parameter
documented (PR01) and a Returns section wherever a function returns a value (RT01). A class
passes PR01 when each constructor parameter is named in its Parameters or its Attributes
section: a dataclass documents its fields as attributes (numpydoc's own PR01 looks at
Parameters only). Not enforced: extended summaries, examples and See Also (ES01, EX01, SA01),
and the style codes GL02, PR03–PR05, PR07, PR08, RT03, RT04, SS02, SS05, SS06 and YD01.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")
validate = numpydoc_validate.validate

PACKAGES = ("afsmc", "baselines", "study", "reports", "afsmc_study")
CHECKS = frozenset(
    {
        "GL01", "GL03", "GL05", "GL06", "GL07", "GL08", "GL09", "GL10",
        "PR01", "PR02", "PR06", "PR09", "PR10", "RT01", "RT02", "RT05",
        "SA02", "SA03", "SA04", "SS01", "SS03", "SS04",
    }
)  # fmt: skip
"""The numpydoc checks every public docstring passes (module docstring)."""


def _public() -> list[str]:
    """``module.name`` of every function and class a module of the packages lists in
    ``__all__`` and defines itself (a re-export is checked where it is defined)."""
    found = set()
    for top in PACKAGES:
        package = importlib.import_module(top)
        modules = [top] + [
            info.name
            for info in pkgutil.walk_packages(package.__path__, f"{top}.")
            if not info.name.endswith("__main__")  # running it is the command line
        ]
        for name in modules:
            module = importlib.import_module(name)
            for attribute in getattr(module, "__all__", ()):
                value = getattr(module, attribute, None)
                if (inspect.isfunction(value) or inspect.isclass(value)) and (
                    value.__module__ == name
                ):
                    found.add(f"{name}.{attribute}")
    return sorted(found)


def _errors(name: str) -> list[tuple[str, str]]:
    """numpydoc's errors of ``name`` among :data:`CHECKS`, a class's PR01 read as the module
    docstring says (its constructor parameters named in Parameters or Attributes)."""
    errors = [(code, message) for code, message in validate(name)["errors"] if code in CHECKS]
    module, _, attribute = name.rpartition(".")
    value = getattr(importlib.import_module(module), attribute)
    if inspect.isclass(value) and any(code == "PR01" for code, _ in errors):
        doc = numpydoc_validate.get_doc_object(value)
        named = {entry.name.lstrip("*") for entry in doc["Parameters"]}
        named |= {entry.name for entry in doc["Attributes"]}
        missing = [p for p in inspect.signature(value).parameters if p not in named]
        errors = [(code, message) for code, message in errors if code != "PR01"]
        if missing:
            errors.append(("PR01", f"constructor parameters {missing} not documented"))
    return errors


def test_every_public_docstring_passes_the_numpydoc_checks() -> None:
    public = _public()
    assert len(public) > 600  # every package walked (676 names when PR01 and RT01 were added)
    failures = [f"{name}: {code} {message}" for name in public for code, message in _errors(name)]
    assert not failures, "\n".join(failures)


def test_the_check_catches_an_undocumented_parameter_and_a_missing_docstring() -> None:
    errors = {code for code, _ in _errors("tests.test_docstrings._undocumented")}
    assert {"GL08"} <= errors
    errors = {code for code, _ in _errors("tests.test_docstrings._wrong_parameter")}
    assert {"PR01", "PR02", "RT01", "SS03"} <= errors


def test_a_class_passes_pr01_by_its_attributes_and_fails_on_an_undocumented_field() -> None:
    assert _errors("tests.test_docstrings._Documented") == []
    errors = _errors("tests.test_docstrings._HalfDocumented")
    assert [code for code, _ in errors] == ["PR01"]
    assert "'gain'" in errors[0][1]


@dataclasses.dataclass
class _Documented:
    """A fixture: its fields documented as attributes.

    Attributes
    ----------
    period : float
        Sample period, s.
    gain : float
        Gain.
    """

    period: float
    gain: float


@dataclasses.dataclass
class _HalfDocumented:
    """A fixture: one field documented, one not.

    Attributes
    ----------
    period : float
        Sample period, s.
    """

    period: float
    gain: float


def _undocumented(x: float) -> float:  # no docstring: the fixture of the test above
    return x


def _wrong_parameter(x: float) -> float:
    """Return x

    Parameters
    ----------
    y : float
        Not a parameter of the function.
    """
    return x
