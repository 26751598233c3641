"""Per-study thresholds: which file ``check`` uses, and a draft of a new study's file.

Each bundled study has its own bounds, ``reports/thresholds/<study>.toml``; ``check`` reads the
study's name from the results' manifest and picks that file (:func:`thresholds_for`).
:func:`draft_thresholds` writes a first version of such a file from a results folder with the
margin policy of the bundled files, to be read and edited by hand before it is committed:

- success and tracked rates per controller: exact lower bounds (any new failure is a
  regression); a rate of 0 gets no check (a lower bound of 0 cannot fail);
- median tail RMS and median TV(u) per controller over its successful runs: upper bounds of
  1.5 × the measured value (2 × below 1e-4 rad, where the error is at the integrator's floor).
"""

from __future__ import annotations

import datetime
import math
from pathlib import Path

import numpy as np
import pandas as pd

from reports.check.thresholds import THRESHOLDS_DIR
from reports.data.input_units import frame_input_unit
from reports.data.result_set import load_result_set
from reports.style import controller_order

__all__ = ["available_studies", "draft_thresholds", "thresholds_for"]


def available_studies() -> list[str]:
    """Study names that have a packaged thresholds file.

    Returns
    -------
    list of str
        The stems of the ``*.toml`` files in :data:`reports.check.thresholds.THRESHOLDS_DIR`,
        sorted.
    """
    return sorted(path.stem for path in THRESHOLDS_DIR.glob("*.toml"))


def thresholds_for(study: str | None) -> Path:
    """The packaged thresholds file of ``study``.

    Parameters
    ----------
    study : str or None
        The study name recorded in the manifest.

    Returns
    -------
    Path

    Raises
    ------
    FileNotFoundError
        If the study has no packaged file (names the study and the studies that have one).
    """
    path = THRESHOLDS_DIR / f"{study}.toml"
    if study is None or not path.is_file():
        raise FileNotFoundError(
            f"manifest study {study!r}: no thresholds file {path.name} in {THRESHOLDS_DIR} "
            f"(expected one of {', '.join(available_studies())}; pass --thresholds FILE, or "
            "write one with --draft)"
        )
    return path


def _up(value: float) -> float:
    """Round up to 3 significant digits (a bound never sits below the value it is from)."""
    if value <= 0 or not math.isfinite(value):
        return value
    scale = 10.0 ** (math.floor(math.log10(value)) - 2)
    return float(f"{math.ceil(value / scale * (1 - 1e-12)) * scale:.3g}")


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _entry(
    name: str,
    label: str,
    metric: str,
    aggregate: str,
    bound: str,
    value: float,
    measured: float,
    margin: str,
) -> str:
    return (
        f"[[check]]\nname = {_toml_string(name)}\ncontroller = {_toml_string(label)}\n"
        f"metric = {_toml_string(metric)}\naggregate = {_toml_string(aggregate)}\n"
        f"{bound} = {value!r}\nmeasured = {measured!r}\nmargin = {_toml_string(margin)}\n"
    )


def draft_thresholds(results_dir: str | Path) -> str:
    """A thresholds file for the study in ``results_dir``, with the policy of the module.

    Parameters
    ----------
    results_dir : str or Path
        A results folder.

    Returns
    -------
    str
        TOML text: a header (study, code version, date, policy) and the checks.
    """
    loaded = load_result_set(results_dir)
    df = loaded.metrics
    study = str(loaded.manifest.get("study", Path(results_dir).name))
    code = loaded.manifest.get("code_version", "unknown")
    today = datetime.date.today().isoformat()
    description = f"Bounds for the {study} study; measured values from its run of {today}"
    blocks = [
        f"# Metric thresholds of the {study.upper()} study (study/configs/{study}.toml); `check`\n"
        f"# picks this file for results whose manifest names the study {study!r}.\n#\n"
        f"# Drafted by `afsmc-study check results/{study} --draft FILE` from its results\n"
        f"# (code {code}, {today}) and read by hand. Margin policy: success / tracked rates\n"
        "# exact; median tail RMS and TV(u) ≤ 1.5 × measured (2 × below 1e-4 rad).\n"
        "# Format: reports/check/thresholds.py.\n",
        f"study = {_toml_string(study)}\ndescription = {_toml_string(description)}\n",
    ]
    for label in controller_order(df["controller"]):
        rows = df[df["controller"] == label]
        ok = rows[rows["success"]]
        n = len(rows)
        for metric in ("success", "tracked"):
            if metric not in rows.columns:
                continue
            k = int(rows[metric].fillna(False).astype(bool).sum())
            if k == 0:
                blocks.append(f"# {label}: {metric} 0/{n}; no lower bound can fail, none set\n")
                continue
            what = "succeeded" if metric == "success" else "stayed within the track band"
            blocks.append(
                _entry(
                    f"{label} {metric} rate",
                    label,
                    metric,
                    "rate",
                    "min",
                    k / n,
                    k / n,
                    f"exact: {k}/{n} runs {what}",
                )
            )
        for metric, unit in (("rms_tail", "rad"), ("u_tv", frame_input_unit(rows))):
            x = pd.to_numeric(ok[metric], errors="coerce").to_numpy(float)
            x = x[np.isfinite(x)]
            if not x.size:
                continue
            measured = float(np.median(x))
            factor = 2.0 if metric == "rms_tail" and measured < 1e-4 else 1.5
            blocks.append(
                _entry(
                    f"{label} median {metric}",
                    label,
                    metric,
                    "median",
                    "max",
                    _up(factor * measured),
                    measured,
                    f"{factor:g} × the measured median ({unit}) of {x.size} successful runs",
                )
            )
    return "\n".join(blocks)
