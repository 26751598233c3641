"""study.run.backends.compile_in_parallel: the warm-up's compiling on two processes at once."""

from __future__ import annotations

import functools
import importlib.util
import multiprocessing
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numba
import numpy as np
import pytest

from afsmc.lowlevel import cache_writable, compiled_for
from study.config.study_config import parse_config
from study.design.scenarios import expand_runs
from study.run import backends
from study.run.backends import compile_in_parallel, run_specs
from study.run.execution import compile_tasks, distinct_controllers, warm_up

N_FUNCTIONS = 6
SIGNATURE = numba.types.float64(numba.types.float64[::1], numba.types.float64)

_TEMPLATE = """
import numba
import numpy as np


@numba.njit(cache=True)
def f{i}(x, a):
    total = 0.0
    for k in range(x.shape[0]):
        total += np.sin(x[k] * a + {i}) * np.cos(x[k] - a) + np.sqrt(abs(x[k]) + {i})
    return total
"""


def toy_module(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, name: str) -> ModuleType:
    """A module of :data:`N_FUNCTIONS` uncompiled ``cache=True`` functions, cached in tmp."""
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "cache"))
    source = tmp_path / f"{name}.py"
    source.write_text("".join(_TEMPLATE.format(i=i) for i in range(N_FUNCTIONS)))
    spec = importlib.util.spec_from_file_location(name, source)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, name, module)
    spec.loader.exec_module(module)
    return module


def functions(module: ModuleType) -> list[Any]:
    return [getattr(module, f"f{i}") for i in range(N_FUNCTIONS)]


def tasks_of(module: ModuleType) -> list[Callable[[], object]]:
    return [functools.partial(compiled_for, f, SIGNATURE) for f in functions(module)]


def counts(module: ModuleType) -> tuple[list[int], list[int]]:
    """Per function: times loaded from the disk cache, times compiled, in this process."""
    hits = [sum(f.stats.cache_hits.values()) for f in functions(module)]
    misses = [sum(f.stats.cache_misses.values()) for f in functions(module)]
    return hits, misses


def assert_compiled_right(module: ModuleType) -> None:
    x = np.linspace(-1.0, 1.0, 7)
    for i, f in enumerate(functions(module)):
        assert f.signatures == [(numba.types.float64[::1], numba.types.float64)]
        assert f(x, 0.5) == f.py_func(x, 0.5), i


def no_helper_left() -> bool:
    return not multiprocessing.active_children()


def test_each_function_is_compiled_once_here_or_in_the_helper_and_loaded_here(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    module = toy_module(tmp_path, monkeypatch, "toy_shared")
    tasks = [lambda: time.sleep(0.3), *tasks_of(module)]  # the helper starts meanwhile
    done = compile_in_parallel(tasks)
    hits, misses = counts(module)
    assert [h + m for h, m in zip(hits, misses, strict=True)] == [1] * N_FUNCTIONS
    assert 1 <= sum(hits) <= done  # the helper's share loaded from its cache files
    assert sum(misses) >= 1  # and this process compiled the rest meanwhile
    assert_compiled_right(module)
    assert no_helper_left()


def test_a_helper_that_crashes_leaves_everything_compiled_here(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    module = toy_module(tmp_path, monkeypatch, "toy_crash")
    monkeypatch.setattr(backends, "_compile_helper", lambda *args: os._exit(3))
    assert compile_in_parallel(tasks_of(module)) == 0
    assert counts(module) == ([0] * N_FUNCTIONS, [1] * N_FUNCTIONS)
    assert_compiled_right(module)


def test_a_helper_that_hangs_is_killed_and_its_tasks_compiled_here(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    module = toy_module(tmp_path, monkeypatch, "toy_hang")
    monkeypatch.setattr(backends, "_compile_helper", lambda *args: time.sleep(600))
    monkeypatch.setattr(backends, "_HELPER_GRACE", 0.5)
    start = time.perf_counter()
    assert compile_in_parallel(tasks_of(module)) == 0
    assert time.perf_counter() - start < 60
    assert counts(module) == ([0] * N_FUNCTIONS, [1] * N_FUNCTIONS)
    assert_compiled_right(module)
    assert no_helper_left()


def test_a_helper_task_that_raises_is_run_again_here() -> None:
    seen: list[int] = []

    def fails() -> None:
        seen.append(os.getpid())
        raise ValueError("no such kernel")

    with pytest.raises(ValueError, match="no such kernel"):
        compile_in_parallel([lambda: time.sleep(0.3), fails])
    assert os.getpid() in seen  # the helper's failure (if it took it) was not the last word
    assert no_helper_left()


def test_ctrl_c_here_kills_the_helper_at_once(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(backends, "_compile_helper", lambda *args: time.sleep(600))

    def interrupted() -> None:
        raise KeyboardInterrupt

    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        compile_in_parallel([interrupted, lambda: None])
    assert time.perf_counter() - start < 10
    assert no_helper_left()


def test_compiled_for_compiles_one_signature_and_refuses_others(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    module = toy_module(tmp_path, monkeypatch, "toy_signature")
    f = module.f0
    assert f.signatures == []  # nothing compiled at import
    assert compiled_for(f, SIGNATURE) is f
    assert compiled_for(f, SIGNATURE) is f  # the second call only returns it
    assert counts(module)[1][0] == 1
    with pytest.raises(TypeError):
        f(np.zeros((2, 2)), 1.0)  # as for @njit(signature): no other compiled
    assert f.signatures == [(numba.types.float64[::1], numba.types.float64)]


def test_compiled_for_does_not_need_numbas_private_flag() -> None:
    """A dispatcher without ``_can_compile`` (another numba) is compiled and frozen anyway."""

    class Dispatcher:
        def __init__(self) -> None:
            self.calls: list[object] = []

        def compile(self, signature: object) -> None:
            self.calls.append(signature)

        def disable_compile(self) -> None:
            self.calls.append("disabled")

    dispatcher = Dispatcher()
    assert compiled_for(dispatcher, SIGNATURE) is dispatcher
    assert dispatcher.calls == [SIGNATURE, "disabled"]


def test_cache_writable_says_whether_the_helper_can_hand_its_work_over(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    module = toy_module(tmp_path, monkeypatch, "toy_writable")
    assert cache_writable(module.f0)
    assert not cache_writable(numba.njit(lambda x: x))  # no disk cache at all
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setattr(module.f1._cache, "_cache_path", str(blocker / "cache"))
    assert not cache_writable(module.f1)


def small_specs(controllers: list[str], learning: bool = False) -> list[Any]:
    blocks = "".join(f'[[controllers]]\nname = "{c}"\n' for c in controllers)
    metrics = "[metrics]\nlearning = true\n" if learning else ""
    text = (
        f'[study]\nname = "warm"\nseed = 3\n{blocks}'
        "[simulation]\nT = 0.05\nTs = 0.001\n"
        "[axes]\nmass = { m1 = [1.0, 2.0] }\n"
        f"initial_angles = [[0.2, 0.2]]\n{metrics}"
    )
    return list(expand_runs(parse_config(text, file="warm.toml")))


def test_compile_tasks_are_the_loop_each_distinct_kernel_and_the_replay_if_needed() -> None:
    specs = small_specs(["afsmc", "smc", "smc-boundary", "lqr"])
    kernels = warm_up(distinct_controllers(specs))
    assert len(compile_tasks(specs)) == 1 + kernels
    learning = small_specs(["afsmc"], learning=True)
    assert len(compile_tasks(learning)) == 1 + 1 + 1 + 1  # loop, replay, kernel, probe
    for task in compile_tasks(learning):
        assert task() is None  # compiled already: a no-op


def test_ctrl_c_in_a_compile_task_is_not_swallowed(monkeypatch: pytest.MonkeyPatch) -> None:
    def interrupted(*args: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr("study.run.execution.function_addresses", interrupted)
    tasks = compile_tasks(small_specs(["smc"]))
    with pytest.raises(KeyboardInterrupt):
        tasks[-1]()


@pytest.mark.parametrize(
    ("jobs", "writable", "parallel"), [(2, True, True), (2, False, False), (1, True, False)]
)
def test_run_specs_compiles_in_parallel_only_with_jobs_and_a_writable_cache(
    jobs: int, writable: bool, parallel: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[int] = []
    monkeypatch.setattr(backends, "loop_cache_writable", lambda: writable)
    monkeypatch.setattr(backends, "compile_in_parallel", lambda tasks: calls.append(len(tasks)))
    specs = small_specs(["smc", "lqr"])
    rows: list[dict[str, Any]] = []
    failures = run_specs(specs, lambda s, row, ts: rows.append(row), jobs=jobs, progress=False)
    assert failures == sum(not row["success"] for row in rows)
    assert len(rows) == len(specs)
    assert calls == ([len(compile_tasks(specs))] if parallel else [])
