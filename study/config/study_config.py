"""Study configs: TOML files, validated completely before any run.

A config has the sections ``[study]``, ``[[controllers]]``, ``[simulation]``, ``[metrics]``,
``[axes]`` (a full factorial), ``[[scenarios]]`` (explicit extra scenarios), ``[sampling]``
(Monte Carlo draws, :mod:`study.config.sampling`, appended as explicit scenarios), ``[output]`` and
``[report]`` (the report's title, reference controller, equivalence margin and which axes
repeat within one unit, :mod:`study.config.report`); see ``study/configs/default.toml`` for an
annotated example and :mod:`study.config.axes` for the axes.

Any problem — malformed TOML, an unknown key, a wrong type, a value out of range,
an unknown controller or a controller parameter its factory rejects — raises one
:class:`ConfigError` naming the file, the dotted field, the value and what was expected.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from afsmc.signals.reference import (
    EXCITING_REFERENCE,
    MAX_MULTISINE_COMPONENTS,
    PAPER_REFERENCE,
    MultisineReference,
    Reference,
    SinusoidalReference,
)
from study.config.axes import (
    Axes,
    ExplicitScenario,
    parse_axes,
    parse_scenarios,
)
from study.config.controllers import ControllerEntry, parse_controllers
from study.config.declarations import METRICS, OUTPUT, SIMULATION, STUDY, declared
from study.config.keys import BoolKey, NumberKey, StringKey
from study.config.report import REPORT_KEYS, ReportConfig, parse_report
from study.config.sampling import parse_sampling, sampled_scenarios
from study.config.validation import (
    MAX_FILE_BYTES,
    ConfigError,
    Where,
    check_number,
    check_pair,
    check_run_length,
    check_table,
    parse_toml,
    read_text_file,
)
from study.errors import UsageError

__all__ = [
    "CONFIG_DIR",
    "METRICS_KEYS",
    "OUTPUT_KEYS",
    "REFERENCE_KEYS",
    "REPORT_KEYS",
    "SECTIONS",
    "SIMULATION_KEYS",
    "STUDY_KEYS",
    "ConfigError",
    "ControllerEntry",
    "MetricsConfig",
    "OutputConfig",
    "ReportConfig",
    "SimulationConfig",
    "StudyConfig",
    "bundled_configs",
    "check_learning_sensor",
    "config_kind",
    "load_config",
    "parse_config",
    "resolve_config",
]

CONFIG_DIR = Path(__file__).parent.parent / "configs"
SECTIONS = (
    "study",
    "controllers",
    "simulation",
    "metrics",
    "axes",
    "scenarios",
    "sampling",
    "output",
    "report",
)
STUDY_KEYS = tuple(STUDY)
SIMULATION_KEYS = tuple(SIMULATION)
REFERENCE_KEYS = ("amplitude", "omega", "phase", "offset")
METRICS_KEYS = tuple(METRICS)
OUTPUT_KEYS = tuple(OUTPUT)


@dataclass(frozen=True)
class SimulationConfig:
    """``[simulation]``: duration, base sample time, RK4 sub-steps, reference, metric tail.

    Attributes
    ----------
    T : float
        Duration of a run, s (default 20).
    Ts : float
        Base controller sample period, s (default 0.001).
    substeps : int
        RK4 steps of the plant per sample (default 1).
    reference : Reference or None
        The study's reference (default the paper's); None (``reference = "plant"``): each
        run's plant's own.
    tail_start : float or None
        Start of the tail window of the tail metrics, s (default None: T/2).
    """

    T: float = float(declared(SIMULATION, "T", NumberKey).fixed_default())
    Ts: float = float(declared(SIMULATION, "Ts", NumberKey).fixed_default())
    substeps: int = int(declared(SIMULATION, "substeps", NumberKey).fixed_default())
    reference: Reference | None = PAPER_REFERENCE
    """The study's reference; None (``reference = "plant"``): each run's plant's own."""
    tail_start: float | None = None


@dataclass(frozen=True)
class MetricsConfig:
    """``[metrics]``: options passed to ``compute_metrics`` (None: its own default).

    Attributes
    ----------
    settle_band : float or None
        Band of the settling time, rad (default None).
    chatter_cutoff_hz : float or None
        Cut-off above which the spectrum of u counts as chattering, Hz (default None).
    track_band : float or None
        A run tracks when it succeeds and max abs(e_i) ≤ track_band over the whole tail, rad
        (default None).
    learning : bool
        Replay every run of a controller with an estimate probe for the learning metrics
        (default False).
    """

    settle_band: float | None = None
    chatter_cutoff_hz: float | None = None
    track_band: float | None = None
    learning: bool = declared(METRICS, "learning", BoolKey).default
    """Replay every run of a controller with an estimate probe for the learning metrics
    (:mod:`study.sim.learning_metrics`)."""


@dataclass(frozen=True)
class OutputConfig:
    """``[output]``: time-series decimation and what to store.

    Attributes
    ----------
    store_every : int
        Store every n-th sample of the time series (default 10; a parsed config's is at most
        the samples of a run, T / Ts).
    timeseries : bool
        Store the time series at all (default True).
    full_nominal : bool
        Also store the nominal runs at full rate (default True).
    """

    store_every: int = int(declared(OUTPUT, "store_every", NumberKey).fixed_default())
    timeseries: bool = declared(OUTPUT, "timeseries", BoolKey).default
    full_nominal: bool = declared(OUTPUT, "full_nominal", BoolKey).default


@dataclass(frozen=True)
class StudyConfig:
    """A validated study config (see the module docstring).

    Attributes
    ----------
    file : str
        The config's file name, as named in errors.
    text : str
        The config's text (its SHA-256 is :attr:`sha256`).
    name : str
        Name of the study (default: the file's stem).
    description : str
        One line describing the study.
    seed : int
        The study seed, from which every seed not given is derived.
    controllers : tuple of ControllerEntry
        The controllers, in config order (swept entries expanded in place).
    simulation : SimulationConfig
        ``[simulation]``.
    metrics : MetricsConfig
        ``[metrics]``.
    axes : Axes or None
        The full-factorial ``[axes]`` (None: the config has none).
    scenarios : tuple of ExplicitScenario
        The explicit ``[[scenarios]]``, then the ``[sampling]`` draws.
    output : OutputConfig
        ``[output]``.
    report : ReportConfig
        ``[report]``.
    """

    file: str
    text: str
    name: str
    description: str
    seed: int
    controllers: tuple[ControllerEntry, ...]
    simulation: SimulationConfig
    metrics: MetricsConfig
    axes: Axes | None
    scenarios: tuple[ExplicitScenario, ...]
    output: OutputConfig
    report: ReportConfig

    @property
    def sha256(self) -> str:
        """SHA-256 of the config text."""
        return hashlib.sha256(self.text.encode()).hexdigest()


def config_kind(path: str | Path) -> str | None:
    """``"tune"`` for a tune config (it has a ``[tune]`` table), else ``"study"``.

    Parameters
    ----------
    path : str or Path
        A config file.

    Returns
    -------
    str or None
        ``"tune"`` or ``"study"``; None for a file that cannot be read as TOML (too large,
        not UTF-8, malformed): reading it as a config says what is wrong with it.
    """
    try:
        if Path(path).stat().st_size > MAX_FILE_BYTES:
            return None
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return None
    return "tune" if isinstance(data.get("tune"), dict) else "study"


_COMMAND = {"study": "afsmc-study run", "tune": "afsmc-study tune"}
"""The command that takes each kind of config."""


def bundled_configs(kind: str | None = "study") -> list[str]:
    """Names of the configs shipped in ``study/configs`` (without ``.toml``).

    Parameters
    ----------
    kind : {"study", "tune"} or None
        Only the study configs (``afsmc-study run``'s, the default), only the tune configs
        (``afsmc-study tune``'s), or None for all of them.

    Returns
    -------
    list of str
        The names, sorted.
    """
    paths = sorted(CONFIG_DIR.glob("*.toml"), key=lambda path: path.stem)
    return [path.stem for path in paths if kind is None or config_kind(path) == kind]


def resolve_config(source: str | Path, kind: str | None = "study") -> Path:
    """A config path from a path or the name of a bundled config (``smoke`` → smoke.toml).

    Parameters
    ----------
    source : str or Path
        A file, or the name of a bundled config.
    kind : {"study", "tune"} or None
        The kind of config the caller reads (:func:`config_kind`); None accepts either.

    Returns
    -------
    Path
        ``source`` when it is a file, else the bundled config of that name.

    Raises
    ------
    FileNotFoundError
        If ``source`` is neither an existing file nor a bundled config name of ``kind`` (the
        message lists those and the closest one: "did you mean 'default'?").
    UsageError
        If ``source`` is a config of the other kind (a tune config given to ``run``): the
        message names the command that takes it.
    """
    path = Path(source)
    bundled = CONFIG_DIR / f"{path.name.removesuffix('.toml')}.toml"
    if path.is_file():
        found = path
    elif path.parent == Path(".") and bundled.is_file():
        found = bundled
    else:
        names = bundled_configs(kind)
        close = difflib.get_close_matches(path.name.removesuffix(".toml"), names, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise FileNotFoundError(
            f"config: {str(source)!r} is neither a file nor a bundled config "
            f"(expected a path or one of {', '.join(names)}){hint}"
        )
    actual = config_kind(found)
    if kind is not None and actual is not None and actual != kind:
        shown = str(source) if found is path else found.stem
        raise UsageError(
            f"config: {shown!r} is a {actual} config, expected a {kind} config "
            f"(run it with: {_COMMAND[actual]} {shown})"
        )
    return found


def load_config(source: str | Path, *, check_controllers: bool = True) -> StudyConfig:
    """Read and validate a study config file (or bundled config name).

    Parameters
    ----------
    source : str or Path
        A path, or the name of a bundled config such as ``"smoke"``.
    check_controllers : bool
        Also check controller names against the registry and build each controller once
        (default True).

    Returns
    -------
    StudyConfig

    Raises
    ------
    ConfigError
        On the first problem found (file, field, value and expectation in the message),
        including a file that is too large or not UTF-8 (the byte offset named).
    FileNotFoundError
        If the config does not exist.
    """
    path = resolve_config(source)
    return parse_config(read_text_file(path), file=str(path), check_controllers=check_controllers)


def parse_config(
    text: str, *, file: str = "<config>", check_controllers: bool = True
) -> StudyConfig:
    """Validate config ``text``; ``file`` is the name used in error messages.

    Parameters
    ----------
    text : str
        The TOML text of the config.
    file : str, optional
        The name used in error messages (default ``"<config>"``); its stem is the study's
        name when ``[study]`` gives none.
    check_controllers : bool, optional
        Also check controller names against the registry and build each controller once
        (default True).

    Returns
    -------
    StudyConfig
        The validated config.
    """
    try:
        data = parse_toml(text, file)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(
            file,
            "TOML syntax",
            _offending_line(text, str(exc)),
            "valid TOML",
            problem=f"{exc}, line {_offending_line(text, str(exc))!r}",
        ) from None
    top = Where(file, "")
    check_table(top, data, SECTIONS, required=("controllers",))
    at = top.key("study")
    study = check_table(at, data.get("study", {}), STUDY_KEYS)
    name = declared(STUDY, "name", StringKey).parse(at, study, fallback=Path(file).stem or "study")
    description = declared(STUDY, "description", StringKey).parse(at, study)
    seed = declared(STUDY, "seed", NumberKey).parse(at, study)
    simulation = _simulation(top.key("simulation"), data.get("simulation", {}))
    controllers = parse_controllers(top.key("controllers"), data["controllers"], check_controllers)
    labels = tuple(entry.label for entry in controllers)
    axes = None
    if "axes" in data:
        axes = parse_axes(top.key("axes"), data["axes"], simulation.T, simulation.Ts, seed)
    scenarios = parse_scenarios(
        top.key("scenarios"),
        data.get("scenarios", []),
        labels,
        axes,
        simulation.T,
        simulation.Ts,
        seed,
    )
    if "sampling" in data:  # Monte Carlo draws, appended as explicit scenarios
        sampled = sampled_scenarios(
            parse_sampling(top.key("sampling"), data["sampling"]), simulation.Ts
        )
        clash = {s.label for s in scenarios} & {s.label for s in sampled}
        if clash:
            raise top.key("scenarios").error(sorted(clash)[0], "a label not used by [sampling]")
        scenarios = scenarios + sampled
    if axes is None and not scenarios:
        raise top.key("axes").error(
            None, "an [axes] table or at least one [[scenarios]] entry", problem="no scenarios"
        )
    metrics = _metrics(top.key("metrics"), data.get("metrics", {}))
    check_learning_sensor(file, metrics, axes, scenarios)
    return StudyConfig(
        file=file,
        text=text,
        name=name,
        description=description,
        seed=seed,
        controllers=controllers,
        simulation=simulation,
        metrics=metrics,
        axes=axes,
        scenarios=scenarios,
        output=_output(top.key("output"), data.get("output", {}), simulation),
        report=parse_report(
            top.key("report"),
            data.get("report", {}),
            name,
            labels,
            tuple(data["axes"]) if isinstance(data.get("axes"), dict) else None,
        ),
    )


def _offending_line(text: str, message: str) -> str:
    marker = "at line "
    if marker not in message:
        return text.splitlines()[-1] if text.strip() else ""
    number = int(message.split(marker)[1].split(",")[0].rstrip(")"))
    lines = text.splitlines()
    return lines[number - 1] if 0 < number <= len(lines) else ""


def _simulation(where: Where, value: Any) -> SimulationConfig:
    table = check_table(where, value, SIMULATION_KEYS)
    T = declared(SIMULATION, "T", NumberKey).parse(where, table)
    Ts = declared(SIMULATION, "Ts", NumberKey).parse(where, table, maximum=T)
    substeps = declared(SIMULATION, "substeps", NumberKey).parse(where, table)
    check_run_length(where.key("Ts"), T, Ts)
    check_run_length(where.key("substeps"), T, Ts, substeps)
    tail_start = declared(SIMULATION, "tail_start", NumberKey).parse(where, table, maximum=T)
    reference = declared(SIMULATION, "reference", StringKey).value(table)
    return SimulationConfig(
        T, Ts, substeps, _reference(where.key("reference"), reference), tail_start
    )


REFERENCES: dict[str, Reference] = {"paper": PAPER_REFERENCE, "exciting": EXCITING_REFERENCE}
"""The bundled references ``[simulation] reference`` names (its declared choices besides
``plant``)."""
_MULTISINE_KEYS = ("amplitude", "omega", "phase")


def _reference(where: Where, value: Any) -> Reference | None:
    if value == "plant":
        return None
    if isinstance(value, str) and value in REFERENCES:
        return REFERENCES[value]
    if not isinstance(value, dict):
        raise where.error(
            value, '"paper", "exciting", "plant" or a table {amplitude, omega, phase, offset}'
        )
    keys = REFERENCE_KEYS
    table = check_table(where, value, keys)
    if any(_is_channel_lists(table.get(key)) for key in _MULTISINE_KEYS):
        return _multisine(where, table)
    pairs = {
        key: check_pair(where.key(key), table[key])
        if key in table
        else getattr(PAPER_REFERENCE, key)
        for key in keys
    }
    return SinusoidalReference(**pairs)


def _is_channel_lists(value: Any) -> bool:
    """Whether ``value`` is a list holding a list: a multisine's amplitudes, ω or phases."""
    return isinstance(value, list) and any(isinstance(item, list) for item in value)


def _multisine(where: Where, table: dict[str, Any]) -> MultisineReference:
    """A reference table whose amplitude, omega or phase is a pair of lists: a multisine."""
    for key in ("amplitude", "omega"):
        if key not in table:
            raise where.key(key).error(
                None,
                f"this key in {where.field}: a multisine reference (a pair of lists) needs "
                "amplitude and omega",
                problem="missing",
            )
    amplitude = _channel_lists(where.key("amplitude"), table["amplitude"])
    omega = _channel_lists(where.key("omega"), table["omega"], minimum=0.0)
    phase = (
        _channel_lists(where.key("phase"), table["phase"])
        if "phase" in table
        else (tuple(0.0 for _ in amplitude[0]), tuple(0.0 for _ in amplitude[1]))
    )
    for key, channels in (("omega", omega), ("phase", phase)):
        for i in range(2):
            if len(channels[i]) != len(amplitude[i]):
                at = where.key(key).index(i)
                raise at.error(
                    table[key][i],
                    f"{len(amplitude[i])} numbers, one per amplitude of "
                    f"{where.key('amplitude').index(i).field}",
                )
    offset = check_pair(where.key("offset"), table["offset"]) if "offset" in table else (0.0, 0.0)
    for i in range(2):
        bound = abs(offset[i]) + sum(abs(a) for a in amplitude[i])
        if not bound < math.pi / 2:
            at = where.key("amplitude").index(i)
            raise at.error(
                table["amplitude"][i],
                "amplitudes within the pendulum's range, |offset| + Σ |amplitude| below "
                f"π/2 ≈ 1.5708 rad (beyond π/2 it counts as fallen; here {bound:.6g} rad)",
            )
    return MultisineReference(amplitude, omega, phase, (offset[0], offset[1]))


def _channel_lists(
    where: Where, value: Any, **bounds: Any
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Two lists of 1 … 16 numbers, one per angle."""
    expected = (
        f"a pair of lists of numbers (one list per angle, 1 to {MAX_MULTISINE_COMPONENTS} each)"
    )
    if not isinstance(value, list) or len(value) != 2:
        raise where.error(value, expected)
    channels = []
    for i, channel in enumerate(value):
        if not isinstance(channel, list) or not 1 <= len(channel) <= MAX_MULTISINE_COMPONENTS:
            raise where.index(i).error(
                channel, f"a list of 1 to {MAX_MULTISINE_COMPONENTS} numbers"
            )
        channels.append(
            tuple(check_number(where.index(i).index(k), v, **bounds) for k, v in enumerate(channel))
        )
    return channels[0], channels[1]


def _metrics(where: Where, value: Any) -> MetricsConfig:
    table = check_table(where, value, METRICS_KEYS)
    return MetricsConfig(
        settle_band=declared(METRICS, "settle_band", NumberKey).parse(where, table),
        chatter_cutoff_hz=declared(METRICS, "chatter_cutoff_hz", NumberKey).parse(where, table),
        track_band=declared(METRICS, "track_band", NumberKey).parse(where, table),
        learning=declared(METRICS, "learning", BoolKey).parse(where, table),
    )


def check_learning_sensor(
    file: str,
    metrics: MetricsConfig,
    axes: Axes | None,
    scenarios: tuple[ExplicitScenario, ...],
) -> None:
    """Refuse ``[metrics] learning = true`` with an active sensor (delay, encoder, estimate):
    the learning replay feeds the controller the true state, not the sensor's reading.

    Parameters
    ----------
    file : str
        The config file the error names.
    metrics : MetricsConfig
        The study's ``[metrics]`` (nothing is checked unless ``learning``).
    axes : Axes or None
        The study's ``[axes]`` (None: none), whose sensors are checked.
    scenarios : tuple of ExplicitScenario
        The study's explicit scenarios, whose sensors are checked.

    Raises
    ------
    ConfigError
        At ``metrics.learning``, naming the first active sensor's entry.
    """
    if not metrics.learning:
        return
    found = [f"axes.sensor[{i}]" for i, s in enumerate(axes.sensor if axes else ()) if s.active]
    found += [f"scenarios[{j}].sensor" for j, e in enumerate(scenarios) if e.sensor.active]
    if found:
        raise ConfigError(
            file,
            "metrics.learning",
            True,
            f"false with an active sensor ({found[0]} delays, quantises or estimates the "
            "measurement): the learning replay does not model the sensor",
        )


def _output(where: Where, value: Any, simulation: SimulationConfig) -> OutputConfig:
    table = check_table(where, value, OUTPUT_KEYS)
    samples = max(1, math.floor(simulation.T / simulation.Ts))  # ≤ MAX_SAMPLES (checked)
    return OutputConfig(
        store_every=declared(OUTPUT, "store_every", NumberKey).parse(
            where,
            table,
            maximum=samples,  # the samples of a run, T / Ts
        ),
        timeseries=declared(OUTPUT, "timeseries", BoolKey).parse(where, table),
        full_nominal=declared(OUTPUT, "full_nominal", BoolKey).parse(where, table),
    )
