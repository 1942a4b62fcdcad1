"""The per-problem time budget of ``armkit solve`` (issue 20): a safety net, exit 2."""

from __future__ import annotations

import signal
import sys
import time
import types

import pytest
from tests.hostile.hostile_helpers import GOOD, run

from armkit.app import ProblemBudgetExceeded, time_budget


@pytest.fixture
def slow_kind(monkeypatch):
    """Route ``dynamics`` to a kind whose solve runs for 30 s (a derivation that hangs)."""
    import armkit.kinds as problems

    module = types.ModuleType("armkit_test_slow_kind")

    def solve(spec, context):
        try:
            time.sleep(30)
        except Exception:  # a kind's broad handler must not swallow the budget
            pass
        raise AssertionError("not stopped")  # pragma: no cover

    module.KIND = problems.Kind("dynamics", (), read=lambda spec: spec, solve=solve)
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setitem(problems.KIND_PACKAGES, "dynamics", module.__name__)


@pytest.mark.skipif(not hasattr(signal, "setitimer"), reason="no interval timers")
def test_a_problem_over_its_budget_is_stopped_with_one_line(slow_kind, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ARMKIT_PROBLEM_SECONDS", "0.3")
    (tmp_path / "a.toml").write_text(GOOD, encoding="utf-8")
    start = time.monotonic()
    status, _, err = run(["solve", "a.toml", "-o", "OUT"])
    assert time.monotonic() - start < 25  # stopped, not slept out
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert status == 2 and len(errors) == 1 and "time budget of 0.3 s" in errors[0], err
    assert "--allow-long" in errors[0] and "Traceback" not in err
    assert (tmp_path / "OUT" / "results.json").is_file()  # the run still reports it


@pytest.mark.skipif(not hasattr(signal, "setitimer"), reason="no interval timers")
def test_an_outer_timer_is_kept():
    runner = signal.getitimer(signal.ITIMER_REAL)  # pytest-timeout's, if any
    handler = signal.signal(signal.SIGALRM, lambda *a: None)
    signal.setitimer(signal.ITIMER_REAL, 100.0)
    try:
        with time_budget(0.05), pytest.raises(ProblemBudgetExceeded):
            time.sleep(5)
        left, _ = signal.getitimer(signal.ITIMER_REAL)
        assert 90 < left <= 100  # restored
        with time_budget(500):  # the outer timer fires first: left alone
            assert signal.getitimer(signal.ITIMER_REAL)[0] <= 100
    finally:
        signal.signal(signal.SIGALRM, handler)
        signal.setitimer(signal.ITIMER_REAL, *runner) if runner[0] else signal.setitimer(
            signal.ITIMER_REAL, 0)
