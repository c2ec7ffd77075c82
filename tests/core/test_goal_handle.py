"""GoalHandle: the one status/reason/cancel state machine the sim, the A1 and the test fakes share."""

from __future__ import annotations

import threading

import pytest

from live_bt.geometry import Pose2D
from live_bt.robot import FailureReason, GoalHandle, NavigationHandle, NavStatus

GOAL = Pose2D(1.0, 2.0, 0.5)


def test_running_until_finished_and_first_outcome_stands():
    h = GoalHandle(GOAL, started=3.0)
    assert isinstance(h, NavigationHandle)
    assert h.status is NavStatus.RUNNING and h.reason is None and h.finished_at is None
    assert h.goal == GOAL and h.started == 3.0 and h.path is None
    assert h.finish(NavStatus.FAILED, FailureReason.STUCK, at=7.5) is True
    assert (h.status, h.reason, h.finished_at) == (NavStatus.FAILED, FailureReason.STUCK, 7.5)
    assert h.finish(NavStatus.SUCCEEDED, at=9.0) is False          # a later outcome does not overwrite
    h.cancel()
    assert (h.status, h.reason, h.finished_at) == (NavStatus.FAILED, FailureReason.STUCK, 7.5)


def test_cancel_ends_a_running_goal_and_calls_the_owner_every_time():
    seen: list[tuple[NavStatus, FailureReason | None]] = []
    t = [4.0]
    h = GoalHandle(GOAL, on_cancel=lambda g: seen.append((g.status, g.reason)), now=lambda: t[0])
    h.cancel()
    assert (h.status, h.reason, h.finished_at) == (NavStatus.CANCELLED, FailureReason.CANCELLED, 4.0)
    t[0] = 5.0
    h.cancel()                                                       # the owner hears it again (to stop the base)
    assert seen == [(NavStatus.CANCELLED, FailureReason.CANCELLED)] * 2 and h.finished_at == 4.0
    done = GoalHandle(GOAL, on_cancel=lambda g: seen.append((g.status, g.reason)))
    done.finish(NavStatus.SUCCEEDED)
    done.cancel()
    assert done.status is NavStatus.SUCCEEDED and done.reason is None
    assert seen[-1] == (NavStatus.SUCCEEDED, None)


def test_on_finish_runs_once_with_the_outcome():
    outcomes: list[str] = []
    h = GoalHandle(GOAL, on_finish=lambda g: outcomes.append(f"{g.status.value}:{g.reason}"))
    h.cancel()
    h.finish(NavStatus.SUCCEEDED)
    h.cancel()
    assert outcomes == ["cancelled:cancelled"]


def test_cannot_finish_as_running():
    h = GoalHandle(GOAL)
    with pytest.raises(ValueError, match="RUNNING"):
        h.finish(NavStatus.RUNNING)
    assert h.status is NavStatus.RUNNING


def test_cancel_holds_the_owners_lock():
    lock = threading.RLock()
    held: list[bool] = []

    def on_cancel(g: GoalHandle) -> None:
        # another thread cannot take the lock while cancel() runs
        probe = threading.Thread(target=lambda: held.append(not lock.acquire(blocking=False)))
        probe.start()
        probe.join()

    GoalHandle(GOAL, on_cancel=on_cancel, lock=lock).cancel()
    assert held == [True]
    assert lock.acquire(blocking=False)                               # released afterwards
    lock.release()
