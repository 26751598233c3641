"""Ctrl-C while runs execute is one path: recorded, and never a run's result."""

from __future__ import annotations

import os
import signal
import time
from typing import Any

import numpy as np
import pytest

from afsmc import registry
from afsmc.adaptive import AdaptiveFuzzySlidingMode, make_afsmc
from study.config.study_config import parse_config
from study.design.scenarios import expand_runs
from study.run import interrupts
from study.run.execution import EXCEPTION_CAUSE, execute_stored


def _ctrl_c() -> None:
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(5)  # the handler raises KeyboardInterrupt here


def test_sigint_while_watching_is_recorded_and_the_handler_restored() -> None:
    before = signal.getsignal(signal.SIGINT)
    with interrupts.watching_interrupts():
        assert not interrupts.interrupt_requested()
        with pytest.raises(KeyboardInterrupt):
            _ctrl_c()
    assert interrupts.interrupt_requested()
    assert signal.getsignal(signal.SIGINT) is before
    with interrupts.watching_interrupts():  # a new watch forgets the old request
        assert not interrupts.interrupt_requested()


def test_an_ignored_sigint_stays_ignored() -> None:
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupts.watching_interrupts():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert not interrupts.interrupt_requested()


class _Swallowing(AdaptiveFuzzySlidingMode):
    """Turns Ctrl-C into another exception, as numba-compiled code can."""

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        try:
            _ctrl_c()
        except KeyboardInterrupt as exc:
            raise SystemError("CPUDispatcher(...) returned a result with an exception set") from exc
        return super().initial_state(x0)


class _Broken(AdaptiveFuzzySlidingMode):
    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        raise SystemError("a genuine failure")


def _spec(name: str, cls: type, request: pytest.FixtureRequest) -> Any:
    def make(**overrides: Any) -> AdaptiveFuzzySlidingMode:
        controller = make_afsmc(**overrides)
        controller.__class__ = cls
        return controller

    registry.register_controller(name, make)
    request.addfinalizer(lambda: registry.unregister_controller(name))
    config = parse_config(
        f'[study]\nname = "x"\n[[controllers]]\nname = "{name}"\n[simulation]\nT = 0.01\n'
        "[axes]\nmass = { m1 = [1.0] }\n",
        file="x.toml",
    )
    return expand_runs(config)[0]


def test_an_interrupt_turned_into_another_exception_is_no_row(
    request: pytest.FixtureRequest,
) -> None:
    spec = _spec("swallowing", _Swallowing, request)
    with pytest.raises(KeyboardInterrupt), interrupts.watching_interrupts():
        execute_stored(spec)


def test_a_failure_without_an_interrupt_is_a_row(request: pytest.FixtureRequest) -> None:
    spec = _spec("broken", _Broken, request)
    with interrupts.watching_interrupts():
        row, series = execute_stored(spec)
    assert row["cause"] == EXCEPTION_CAUSE
    assert row["message"] == "SystemError: a genuine failure"
    assert series is None
