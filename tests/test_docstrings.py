"""numpydoc validation of every public function and class (each module's ``__all__``).

The checks enforced are those every public docstring meets (:data:`CHECKS`): a docstring at all
(GL08), a one-line summary ending in a period (SS01, SS03, SS04), no parameter documented that
the signature does not have (PR02), well-formed parameter and return entries (PR06, PR09, PR10,
RT02, RT05) and sections (GL01, GL03, GL05–GL07, GL09, GL10, SA02–SA04). Not enforced, with
their counts when the checks were chosen: every parameter documented (PR01: 234 functions, 86
classes, whose fields are documented as attributes), a Returns section (RT01: 207), extended
summaries, examples and See Also (ES01, EX01, SA01), and the style codes GL02, PR03–PR05, PR07,
PR08, RT03, RT04, SS02, SS05, SS06 and YD01.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

validate = pytest.importorskip("numpydoc.validate").validate

PACKAGES = ("afsmc", "baselines", "study", "reports", "afsmc_study")
CHECKS = frozenset(
    {
        "GL01", "GL03", "GL05", "GL06", "GL07", "GL08", "GL09", "GL10",
        "PR02", "PR06", "PR09", "PR10", "RT02", "RT05",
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


def test_every_public_docstring_passes_the_numpydoc_checks() -> None:
    public = _public()
    assert len(public) > 500  # every package walked (615 names when the checks were chosen)
    failures = [
        f"{name}: {code} {message}"
        for name in public
        for code, message in validate(name)["errors"]
        if code in CHECKS
    ]
    assert not failures, "\n".join(failures)


def test_the_check_catches_an_undocumented_parameter_and_a_missing_docstring() -> None:
    errors = {code for code, _ in validate("tests.test_docstrings._undocumented")["errors"]}
    assert {"GL08"} <= errors
    errors = {code for code, _ in validate("tests.test_docstrings._wrong_parameter")["errors"]}
    assert {"PR02", "SS03"} <= errors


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
