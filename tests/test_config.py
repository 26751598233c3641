"""study.config.study_config: good configs load; each bad one fails with one clear error."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from study.config.study_config import (
    ConfigError,
    bundled_configs,
    load_config,
    parse_config,
    resolve_config,
)

SECTIONS = {
    "study": '[study]\nname = "tiny"\nseed = 1\n',
    "controllers": '[[controllers]]\nname = "afsmc"\n',
    "simulation": "[simulation]\nT = 1.0\nTs = 0.001\n",
    "axes": (
        "[axes]\n"
        'disturbance = [{ label = "none", kind = "none" },'
        ' { label = "kick", kind = "impulse", amplitude = 1.0, t_on = 0.5, width = 0.01 }]\n'
        "mass = { m1 = [1.0, 2.0] }\n"
        "initial_angles = [[0.2, 0.2], [0.0, 0.1]]\n"
    ),
    "extra": "",
}


def make_text(**overrides: str) -> str:
    """A config text from SECTIONS with some sections replaced."""
    return "\n".join({**SECTIONS, **overrides}.values())


def test_good_config_loads(tmp_path: Path) -> None:
    file = tmp_path / "good.toml"
    file.write_text(make_text())
    config = load_config(file)
    assert config.name == "tiny"
    assert config.seed == 1
    assert config.file == str(file)
    assert [c.label for c in config.controllers] == ["afsmc"]
    assert config.simulation.T == 1.0
    assert config.axes is not None
    assert [d.label for d in config.axes.disturbance] == ["none", "kick"]
    assert [m.m1 for m in config.axes.mass] == [1.0, 2.0]
    assert config.axes.u_max == (math.inf,)
    assert config.axes.Ts == (0.001,)
    assert config.output.store_every == 10


def test_linspace_lists_and_mass_forms() -> None:
    text = make_text(
        axes=(
            "[axes]\ninitial_angles = { q1 = { start = -0.2, stop = 0.2, num = 3 }, q2 = [0.1] }\n"
            "mass = [0.5, { m0 = 2.0, l = 1.5 }]\n"
        )
    )
    config = parse_config(text, file="inline.toml")
    assert config.axes is not None
    assert config.axes.initial_angles == ((-0.2, 0.1), (0.0, 0.1), (0.2, 0.1))
    assert [(m.m0, m.m1, m.l) for m in config.axes.mass] == [(1.0, 0.5, 1.0), (2.0, 1.0, 1.5)]


def test_sweep_expands_controllers() -> None:
    text = make_text(
        controllers=(
            '[[controllers]]\nlabel = "a{adaptation_scale:g}"\nname = "afsmc"\n'
            "params = { blend_width = 0.1 }\nsweep = { adaptation_scale = [0, 10] }\n"
            '[[controllers]]\nname = "afsmc"\nlabel = "b"\nsweep = { K = [1, 2] }\n'
        )
    )
    config = parse_config(text, file="sweep.toml")
    assert [(c.label, c.params) for c in config.controllers] == [
        ("a0", {"blend_width": 0.1, "adaptation_scale": 0}),
        ("a10", {"blend_width": 0.1, "adaptation_scale": 10}),
        ("b[K=1]", {"K": 1}),
        ("b[K=2]", {"K": 2}),
    ]


def test_bundled_configs_resolve() -> None:
    assert {"default", "smoke", "ablation", "roa"} <= set(bundled_configs())
    assert resolve_config("smoke").name == "smoke.toml"
    with pytest.raises(FileNotFoundError, match="neither a file nor a bundled config"):
        resolve_config("no-such-config")


# (case id, section overrides, field named in the error, value text named in the error)
BAD = [
    ("toml-syntax", {"study": '[study\nname = "x"\n'}, "TOML syntax", "[study"),
    ("toml-duplicate-key", {"study": "[study]\nseed = 1\nseed = 2\n"}, "TOML syntax", "seed"),
    ("unknown-section", {"extra": "[simulations]\nT = 1.0\n"}, "simulations", "{'T': 1.0}"),
    ("unknown-study-key", {"study": '[study]\nnmae = "x"\n'}, "study.nmae", "'x'"),
    ("seed-negative", {"study": "[study]\nseed = -1\n"}, "study.seed", "-1"),
    ("seed-string", {"study": '[study]\nseed = "one"\n'}, "study.seed", "'one'"),
    ("T-zero", {"simulation": "[simulation]\nT = 0\n"}, "simulation.T", "0"),
    ("T-negative", {"simulation": "[simulation]\nT = -5.0\n"}, "simulation.T", "-5.0"),
    ("Ts-zero", {"simulation": "[simulation]\nT = 1.0\nTs = 0.0\n"}, "simulation.Ts", "0.0"),
    ("Ts-negative", {"simulation": "[simulation]\nTs = -0.001\n"}, "simulation.Ts", "-0.001"),
    ("Ts-above-T", {"simulation": "[simulation]\nT = 1.0\nTs = 2.0\n"}, "simulation.Ts", "2.0"),
    (
        "substeps-float",
        {"simulation": "[simulation]\nsubsteps = 1.5\n"},
        "simulation.substeps",
        "1.5",
    ),
    (
        "reference-name",
        {"simulation": '[simulation]\nreference = "papr"\n'},
        "simulation.reference",
        "'papr'",
    ),
    (
        "reference-pair",
        {"simulation": "[simulation]\nreference = { amplitude = [1, 2, 3] }\n"},
        "simulation.reference.amplitude",
        "[1, 2, 3]",
    ),
    (
        "tail-after-T",
        {"simulation": "[simulation]\nT = 1.0\ntail_start = 3.0\n"},
        "simulation.tail_start",
        "3.0",
    ),
    ("no-controllers", {"controllers": ""}, "controllers", "missing"),
    (
        "controller-unknown",
        {"controllers": '[[controllers]]\nname = "afsmcc"\n'},
        "controllers[0].name",
        "'afsmcc'",
    ),
    (
        "controller-no-name",
        {"controllers": '[[controllers]]\nlabel = "x"\n'},
        "controllers[0].name",
        "missing",
    ),
    (
        "controller-key",
        {"controllers": '[[controllers]]\nname = "afsmc"\nparam = {}\n'},
        "controllers[0].param",
        "{}",
    ),
    (
        "param-value",
        {"controllers": '[[controllers]]\nname = "afsmc"\nparams = { alpha1 = -1 }\n'},
        "controllers[0].params.alpha1",
        "-1",
    ),
    (
        "param-unknown",
        {"controllers": '[[controllers]]\nname = "afsmc"\nparams = { alpah1 = 2 }\n'},
        "controllers[0].params.alpah1",
        "2",
    ),
    (
        "param-type",
        {"controllers": '[[controllers]]\nname = "afsmc"\nparams = { adaptation_scale = "big" }\n'},
        "controllers[0].params.adaptation_scale",
        "'big'",
    ),
    (
        "duplicate-label",
        {"controllers": '[[controllers]]\nname = "afsmc"\n[[controllers]]\nname = "afsmc"\n'},
        "controllers[1].label",
        "'afsmc'",
    ),
    (
        "sweep-template",
        {
            "controllers": '[[controllers]]\nname = "afsmc"\nlabel = "x{K}"\n'
            "sweep = { gamma = [0.1, 1.0] }\n"
        },
        "controllers[0].label",
        "'x{K}'",
    ),
    (
        "params-not-table",
        {"controllers": '[[controllers]]\nname = "afsmc"\nparams = 5\n'},
        "controllers[0].params",
        "5",
    ),
    (
        "sweep-empty-list",
        {"controllers": '[[controllers]]\nname = "afsmc"\nsweep = { K = [] }\n'},
        "controllers[0].sweep.K",
        "[]",
    ),
    (
        "t-on-bool",
        {"axes": '[axes]\ndisturbance = [{ kind = "step", t_on = true }]\n'},
        "axes.disturbance[0].t_on",
        "True",
    ),
    ("unknown-axis", {"axes": "[axes]\nmasses = [1.0]\n"}, "axes.masses", "[1.0]"),
    (
        "mass-negative",
        {"axes": "[axes]\nmass = { m1 = [0.5, 1.0, -2.0] }\n"},
        "axes.mass.m1[2]",
        "-2.0",
    ),
    ("mass-zero-list", {"axes": "[axes]\nmass = [1.0, 0]\n"}, "axes.mass[1]", "0"),
    ("mass-string", {"axes": '[axes]\nmass = { m0 = "heavy" }\n'}, "axes.mass.m0", "'heavy'"),
    ("empty-axis", {"axes": "[axes]\ninitial_angles = []\n"}, "axes.initial_angles", "[]"),
    (
        "angle-shape",
        {"axes": "[axes]\ninitial_angles = [[0.2]]\n"},
        "axes.initial_angles[0]",
        "[0.2]",
    ),
    (
        "angle-range",
        {"axes": "[axes]\ninitial_angles = [[0.2, 2.0]]\n"},
        "axes.initial_angles[0][1]",
        "2.0",
    ),
    (
        "disturbance-kind",
        {"axes": '[axes]\ndisturbance = [{ label = "g", kind = "gust" }]\n'},
        "axes.disturbance[0].kind",
        "'gust'",
    ),
    (
        "disturbance-key",
        {"axes": '[axes]\ndisturbance = [{ kind = "constant", amplitud = 1 }]\n'},
        "axes.disturbance[0].amplitud",
        "1",
    ),
    (
        "impulse-width",
        {
            "axes": '[axes]\ndisturbance = [{ kind = "none" }, '
            '{ kind = "impulse", amplitude = 1.0, width = 0.0 }]\n'
        },
        "axes.disturbance[1].width",
        "0.0",
    ),
    (
        "amplitude-length",
        {"axes": '[axes]\ndisturbance = [{ kind = "constant", amplitude = [1, 2, 3] }]\n'},
        "axes.disturbance[0].amplitude",
        "[1, 2, 3]",
    ),
    (
        "disturbance-label-twice",
        {"axes": '[axes]\ndisturbance = [{ label = "a" }, { label = "a", kind = "constant" }]\n'},
        "axes.disturbance[1].label",
        "'a'",
    ),
    ("u-max-zero", {"axes": "[axes]\nu_max = [10.0, 0]\n"}, "axes.u_max[1]", "0"),
    ("Ts-axis-negative", {"axes": "[axes]\nTs = [0.001, -0.002]\n"}, "axes.Ts[1]", "-0.002"),
    (
        "noise-negative",
        {"axes": "[axes]\nmeasurement_noise = [{ q = -0.1 }]\n"},
        "axes.measurement_noise[0].q",
        "-0.1",
    ),
    ("store-every-zero", {"extra": "[output]\nstore_every = 0\n"}, "output.store_every", "0"),
    ("output-bool", {"extra": '[output]\ntimeseries = "yes"\n'}, "output.timeseries", "'yes'"),
    ("metrics-band", {"extra": "[metrics]\nsettle_band = 0\n"}, "metrics.settle_band", "0"),
    (
        "scenario-controller",
        {"extra": '[[scenarios]]\ncontrollers = ["nope"]\n'},
        "scenarios[0].controllers[0]",
        "'nope'",
    ),
    (
        "scenario-controller-repeated",
        {"extra": '[[scenarios]]\ncontrollers = ["afsmc", "afsmc"]\n'},
        "scenarios[0].controllers[1]",
        "'afsmc'",
    ),
    (
        "scenario-disturbance",
        {"extra": '[[scenarios]]\ndisturbance = "gale"\n'},
        "scenarios[0].disturbance",
        "'gale'",
    ),
    ("scenario-mass", {"extra": "[[scenarios]]\nmass = -1.0\n"}, "scenarios[0].mass", "-1.0"),
    # bounds: what passed validation and then could not run (limits in study.config.validation)
    (
        "Ts-absurd",
        {"simulation": "[simulation]\nT = 1.0\nTs = 1e-300\n"},
        "simulation.Ts",
        "1e-300",
    ),
    ("T-absurd", {"simulation": "[simulation]\nT = 1e9\n"}, "simulation.Ts", "1e+09"),
    (
        "substeps-absurd",
        {"simulation": "[simulation]\nT = 1.0\nsubsteps = 1000000000\n"},
        "simulation.substeps",
        "1000000000",
    ),
    (
        "rk4-steps",
        {"simulation": "[simulation]\nT = 20.0\nsubsteps = 10000\n"},
        "simulation.substeps",
        "2e+08",
    ),
    ("Ts-axis-absurd", {"axes": "[axes]\nTs = [0.001, 1e-9]\n"}, "axes.Ts[1]", "1e-09"),
    ("scenario-Ts-absurd", {"extra": "[[scenarios]]\nTs = 1e-12\n"}, "scenarios[0].Ts", "1e-12"),
    (
        "num-absurd",
        {"axes": "[axes]\nmass = { m1 = { start = 1, stop = 2, num = 100000000000 } }\n"},
        "axes.mass.m1.num",
        "100000000000",
    ),
    (
        "num-float",
        {"axes": "[axes]\nmass = { m1 = { start = 1, stop = 2, num = 1e11 } }\n"},
        "axes.mass.m1.num",
        "100000000000.0",
    ),
    (
        "angle-product",
        {
            "axes": "[axes]\ninitial_angles = { q1 = { start = -0.5, stop = 0.5, "
            "num = 5000 }, q2 = { start = -0.5, stop = 0.5, num = 5000 } }\n"
        },
        "axes.initial_angles",
        "25,000,000",
    ),
    (
        "description-long",
        {"study": '[study]\ndescription = "' + "x" * 20_000 + '"\n'},
        "study.description",
        "20,000 characters",
    ),
    (
        "label-long",
        {"controllers": '[[controllers]]\nname = "afsmc"\nlabel = "' + "y" * 300 + '"\n'},
        "controllers[0].label",
        "300 characters",
    ),
    (
        "label-mathtext",
        {"controllers": '[[controllers]]\nname = "afsmc"\nlabel = "$\\\\undefinedmacro{$"\n'},
        "controllers[0].label",
        "undefinedmacro",
    ),
    (
        "disturbance-label-mathtext",
        {"axes": '[axes]\ndisturbance = [{ label = "$x^$" }]\n'},
        "axes.disturbance[0].label",
        "$x^$",
    ),
    (
        "scenario-label-mathtext",
        {"extra": '[[scenarios]]\nlabel = "$\\\\frac{$"\n'},
        "scenarios[0].label",
        "frac",
    ),
    ("duplicate-u-max", {"axes": "[axes]\nu_max = [10.0, 20.0, 10.0]\n"}, "axes.u_max[2]", "10.0"),
    (
        "duplicate-Ts",
        {"axes": "[axes]\nTs = { start = 0.001, stop = 0.001000000000001, num = 3 }\n"},
        "axes.Ts[1]",
        "0.001",
    ),
    (
        "duplicate-angles",
        {"axes": "[axes]\ninitial_angles = [[0.2, 0.2], [0.2, 0.2]]\n"},
        "axes.initial_angles[1]",
        "(0.2, 0.2)",
    ),
    (
        "duplicate-mass",
        {"axes": "[axes]\nmass = { m1 = [1.0, 2.0, 1.0] }\n"},
        "axes.mass[2]",
        "m1=1.0",
    ),
    (
        "duplicate-noise",
        {"axes": "[axes]\nmeasurement_noise = [{ q = 0.1, seed = 1 }, { q = 0.1, seed = 1 }]\n"},
        "axes.measurement_noise[1]",
        "q=0.1",
    ),
    (
        "params-nominal",
        {"controllers": '[[controllers]]\nname = "afsmc"\nparams = { nominal = "x" }\n'},
        "controllers[0].params.nominal",
        "'x'",
    ),
    (
        "params-nominal-fsmc",
        {"controllers": '[[controllers]]\nname = "fsmc"\nparams = { nominal = { m1 = 2.0 } }\n'},
        "controllers[0].params.nominal",
        "{'m1': 2.0}",
    ),
    (
        "params-name",
        {"controllers": '[[controllers]]\nname = "afsmc"\nparams = { name = "mine" }\n'},
        "controllers[0].params.name",
        "'mine'",
    ),
    (
        "angle-plus-half-pi",
        {"axes": "[axes]\ninitial_angles = [[1.5707963267948966, 0.2]]\n"},
        "axes.initial_angles[0][0]",
        "< 1.5708",
    ),
    (
        "angle-table-plus-half-pi",
        {"axes": "[axes]\ninitial_angles = { q1 = [0.1], q2 = [1.5707963267948966] }\n"},
        "axes.initial_angles.q2[0]",
        "1.5707963267948966",
    ),
    (
        "scenario-angle-plus-half-pi",
        {"extra": "[[scenarios]]\ninitial_angles = [0.1, 1.5707963267948966]\n"},
        "scenarios[0].initial_angles[1]",
        "< 1.5708",
    ),
    (
        "sampling-angle-plus-half-pi",
        {"extra": "[sampling]\nn = 4\nq1_0 = [0.0, 1.5707963267948966]\n"},
        "sampling.q1_0[1]",
        "< 1.5708",
    ),
    (
        "params-and-sweep",
        {
            "controllers": '[[controllers]]\nname = "afsmc"\nlabel = "a{K:g}"\n'
            "params = { K = 5.0 }\nsweep = { K = [1.0, 2.0] }\n"
        },
        "controllers[0].sweep.K",
        "'K' is both in params and in sweep",
    ),
    (
        "noise-components-huge",
        {
            "axes": '[axes]\ndisturbance = [{ kind = "noise", amplitude = 0.1, cutoff = 5.0,'
            " components = 2000000000 }]\n"
        },
        "axes.disturbance[0].components",
        "≤ 512",
    ),
    (
        "noise-components-slow",
        {
            "extra": '[[scenarios]]\ndisturbance = { kind = "noise", amplitude = 0.1, '
            "cutoff = 5.0, components = 100000000 }\n"
        },
        "scenarios[0].disturbance.components",
        "100000000",
    ),
    (
        "noise-seed-int64",
        {
            "axes": '[axes]\ndisturbance = [{ kind = "noise", amplitude = 0.1, cutoff = 5.0,'
            " seed = 9223372036854775808 }]\n"
        },
        "axes.disturbance[0].seed",
        "≤ 9,223,372,036,854,775,807",
    ),
    (
        "measurement-seed-int64",
        {"axes": "[axes]\nmeasurement_noise = [{ q = 0.01, seed = 9223372036854775808 }]\n"},
        "axes.measurement_noise[0].seed",
        "9223372036854775808",
    ),
    (
        "store-every-huge",
        {"extra": "[output]\nstore_every = 1000000000000000000000\n"},
        "output.store_every",
        "≤ 1,000",
    ),
    (
        "sampling-n-huge",
        {"extra": "[sampling]\nn = 1000000000\nm1 = [0.5, 2.0]\n"},
        "sampling.n",
        "≤ 50,000",
    ),
    (
        "study-seed-int64",
        {"study": '[study]\nname = "tiny"\nseed = 9223372036854775808\n'},
        "study.seed",
        "≤ 9,223,372,036,854,775,807",
    ),
    (
        "actuator-bandwidth",
        {"axes": "[axes]\nactuator = [{ label = 'a', bandwidth = -1.0 }]\n"},
        "axes.actuator[0].bandwidth",
        "-1.0",
    ),
    (
        "actuator-label-ideal",
        {"axes": "[axes]\nactuator = [{ label = 'ideal', rate_limit = 100.0 }]\n"},
        "axes.actuator[0].label",
        "'ideal'",
    ),
    (
        "sensor-delay",
        {"axes": "[axes]\nsensor = [{ label = 'a' }, { label = 'b', delay = -1 }]\n"},
        "axes.sensor[1].delay",
        "-1",
    ),
    (
        "sensor-rate",
        {"axes": "[axes]\nsensor = [{ rate = 'derived' }]\n"},
        "axes.sensor[0].rate",
        "'derived'",
    ),
    (
        "scenario-sensor-label",
        {"extra": "[[scenarios]]\nsensor = 'nope'\n"},
        "scenarios[0].sensor",
        "'nope'",
    ),
    (
        "friction-carriage-negative",
        {"axes": "[axes]\nfriction = [{ carriage_coulomb = -1.0 }]\n"},
        "axes.friction[0].carriage_coulomb",
        "-1.0",
    ),
    (
        "learning-with-sensor",
        {
            "axes": "[axes]\nsensor = [{ delay = 0.001 }]\n",
            "extra": "[metrics]\nlearning = true\n",
        },
        "metrics.learning",
        "True",
    ),
    (
        "sampling-seed-int64",
        {"extra": "[sampling]\nn = 4\nseed = 9223372036854775808\nm1 = [0.5, 2.0]\n"},
        "sampling.seed",
        "≤ 9,223,372,036,854,775,807",
    ),
]


@pytest.mark.parametrize(("case", "overrides", "field", "value"), BAD, ids=[b[0] for b in BAD])
def test_bad_config_names_file_field_and_value(
    tmp_path: Path, case: str, overrides: dict[str, str], field: str, value: str
) -> None:
    file = tmp_path / f"bad-{case}.toml"
    file.write_text(make_text(**overrides))
    with pytest.raises(ConfigError) as info:
        load_config(file)
    message = str(info.value)
    assert str(file) in message, message
    assert f": {field}:" in message, message
    assert value in message, message
    assert "expected" in message, message
    assert info.value.field == field
    assert "\n" not in message


@pytest.mark.parametrize(
    ("case", "data", "offset"),
    [
        (
            "latin-1",
            make_text().replace("tiny", "tïny").encode("latin-1"),
            make_text().index("tiny"),
        ),
        ("utf-16", make_text().encode("utf-16"), 0),
    ],
)
def test_undecodable_config_names_file_and_byte(
    tmp_path: Path, case: str, data: bytes, offset: int
) -> None:
    file = tmp_path / f"{case}.toml"
    file.write_bytes(data)
    with pytest.raises(ConfigError) as info:
        load_config(file)
    message = str(info.value)
    assert message.startswith(f"{file}: (encoding): byte {offset + (case == 'latin-1')} ")
    assert "expected a UTF-8 text file" in message
    assert info.value.field == "(encoding)"


def test_oversized_config_file(tmp_path: Path) -> None:
    file = tmp_path / "huge.toml"
    file.write_text(make_text() + "#" * 1_000_001 + "\n")
    with pytest.raises(
        ConfigError,
        match=r"huge\.toml: \(file size\): got 1,000,\d\d\d bytes, "
        r"expected a file of ≤ 1,000,000 bytes",
    ):
        load_config(file)


def test_literal_dollars_are_accepted() -> None:
    text = make_text(controllers='[[controllers]]\nname = "afsmc"\nlabel = "costs $5"\n')
    assert parse_config(text).controllers[0].label == "costs $5"
    text = make_text(controllers='[[controllers]]\nname = "afsmc"\nlabel = "$\\\\alpha$ = 1"\n')
    assert parse_config(text).controllers[0].label == "$\\alpha$ = 1"


def test_corpus_is_large_enough() -> None:
    assert len(BAD) >= 20
    assert len({b[2] for b in BAD}) >= 20  # distinct fields


def test_config_error_is_a_value_error() -> None:
    with pytest.raises(ValueError, match=r"x\.toml: simulation\.T: got -1"):
        parse_config(make_text(simulation="[simulation]\nT = -1\n"), file="x.toml")


@pytest.mark.parametrize("name", ["smoke", "ablation", "default"])
def test_count_runs_matches_the_expansion(name: str) -> None:
    from study.design.scenarios import count_runs, expand_runs

    config = load_config(name)
    assert count_runs(config) == len(expand_runs(config))


def test_a_swept_entry_is_one_family_named_by_its_template_or_its_family_key() -> None:
    text = make_text(
        controllers=(
            '[[controllers]]\nlabel = "a{K:g}"\nname = "smc"\nsweep = { K = [1, 2] }\n'
            '[[controllers]]\nlabel = "b{K:g}"\nfamily = "B line"\nname = "smc"\n'
            "sweep = { K = [3] }\n"
            '[[controllers]]\nname = "lqr"\n'
        )
    )
    config = parse_config(text, file="family.toml")
    assert [(c.label, c.family, c.swept) for c in config.controllers] == [
        ("a1", "a{K:g}", ("K",)),
        ("a2", "a{K:g}", ("K",)),
        ("b3", "B line", ("K",)),
        ("lqr", "lqr", ()),
    ]


def test_deeply_nested_toml_is_a_config_error(tmp_path: Path) -> None:
    from study.tune.config import parse_tune_config
    from study.tune.tuned_params import read_tuned

    file = tmp_path / "deep.toml"
    file.write_text("x = " + "[" * 100_000 + "]" * 100_000 + "\n")
    for read in (load_config, read_tuned):
        with pytest.raises(ConfigError, match=r"deep\.toml: TOML syntax: nesting too deep"):
            read(file)
    with pytest.raises(ConfigError, match=r"t\.toml: TOML syntax: nesting too deep"):
        parse_tune_config(file.read_text(), file="t.toml")


@pytest.mark.parametrize(("kind", "words"), [("folder", "a folder"), ("device", "not a regular")])
def test_a_config_path_that_is_not_a_regular_file_is_refused(
    tmp_path: Path, kind: str, words: str
) -> None:
    from study.config.validation import read_text_file

    path = tmp_path if kind == "folder" else Path("/dev/zero")  # /dev/zero: size 0, endless
    with pytest.raises(ConfigError, match=f"{path}: \\(file\\): this is {words}") as info:
        read_text_file(path)
    assert info.value.field == "(file)"
    with pytest.raises(FileNotFoundError):
        read_text_file(tmp_path / "missing.toml")


def test_the_bundled_study_configs_leave_out_the_tune_configs() -> None:
    studies, tunes = bundled_configs(), bundled_configs("tune")
    assert {"tune", "tune-smoke"} <= set(tunes)
    assert not set(studies) & set(tunes)
    assert sorted([*studies, *tunes]) == sorted(bundled_configs(None))
    assert studies == sorted(studies)


def test_run_tune_refers_to_the_tune_command(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """``run tune`` was offered as a bundled study, then failed on the key ``tune``."""
    from afsmc_study.main import main

    monkeypatch.chdir(tmp_path)
    assert main(["run", "tune", "--no-report"]) == 2
    err = capsys.readouterr().err
    assert "'tune' is a tune config, expected a study config" in err
    assert "(run it with: afsmc-study tune tune)" in err
    assert "unknown key" not in err
    assert list(tmp_path.iterdir()) == []  # refused before any folder is made
    assert main(["tune", "default"]) == 2
    assert "(run it with: afsmc-study run default)" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "bundled study config name: ablation, arm, arm-frontier, default," in help_text
    listed = help_text.split("bundled study config name: ", 1)[1].split(" (default:")[0]
    assert "tune" not in listed.split(", ")


def test_a_tune_config_file_given_to_run_is_named_as_one(tmp_path: Path) -> None:
    file = tmp_path / "mine.toml"
    file.write_text('[tune]\nname = "mine"\nbase = "smoke"\nseeds = [1]\n', encoding="utf-8")
    with pytest.raises(ValueError, match=r"is a tune config.*afsmc-study tune .*mine\.toml"):
        load_config(file)


@pytest.mark.parametrize(
    ("given", "hint"),
    [("defualt", "default"), ("smoek", "smoke"), ("learning_paper", "learning-paper")],
)
def test_a_mistyped_bundled_name_gets_the_closest_one(given: str, hint: str) -> None:
    with pytest.raises(FileNotFoundError, match=f"did you mean '{hint}'\\?$"):
        resolve_config(given)


def test_a_name_far_from_any_gets_no_hint() -> None:
    with pytest.raises(FileNotFoundError) as info:
        resolve_config("xyzzy-plugh")
    assert "did you mean" not in str(info.value)


@pytest.mark.parametrize(
    ("section", "text", "field", "hint"),
    [
        ("simulation", "[simulation]\nT = 1.0\nTss = 0.001\n", "simulation.Tss", "Ts"),
        ("study", '[study]\nname = "tiny"\nsede = 1\n', "study.sede", "seed"),
        ("extra", "[metrics]\nsettle_bnad = 0.01\n", "metrics.settle_bnad", "settle_band"),
    ],
)
def test_a_mistyped_key_gets_the_closest_one(
    section: str, text: str, field: str, hint: str
) -> None:
    with pytest.raises(ConfigError) as info:
        parse_config(make_text(**{section: text}), file="t.toml")
    assert info.value.field == field
    assert str(info.value).endswith(f"did you mean {hint!r}?")


def test_a_mistyped_top_level_table_gets_the_closest_one() -> None:
    with pytest.raises(ConfigError, match=r"did you mean 'controllers'\?$"):
        parse_config(make_text(extra='[[controlers]]\nname = "lqr"\n'), file="t.toml")


def test_a_mistyped_controller_name_gets_the_closest_one() -> None:
    text = make_text(controllers='[[controllers]]\nname = "afsm"\n')
    with pytest.raises(ConfigError) as info:
        parse_config(text, file="t.toml")
    assert info.value.field == "controllers[0].name"
    assert str(info.value).endswith("did you mean 'afsmc'?")


def test_a_mistyped_controller_parameter_gets_the_closest_one() -> None:
    text = make_text(controllers='[[controllers]]\nname = "smc"\nparams = { alpa1 = 1.0 }\n')
    with pytest.raises(ConfigError, match=r"did you mean 'alpa1' → 'alpha1'\?"):
        parse_config(text, file="t.toml")
