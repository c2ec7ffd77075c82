"""A robot whose tree finished resumes when the server hands it a new plan (reallocation on failure)."""

from py_trees.common import Status

from live_bt.executive.runtime import RobotRuntime
from live_bt.results.run_log import RunLog


class _Tree:
    def __init__(self):
        self.status, self.ticks = Status.INVALID, 0

    def tick_once(self):
        self.ticks += 1
        self.status = Status.SUCCESS

    def tip(self):
        return None


class _Server:
    def __init__(self):
        self.version = 1

    def plan_version(self, robot):
        return self.version


class _Ctx:
    failed, state, last_failure = False, "covering", None

    def __init__(self):
        self.events = []

    def event(self, text):
        self.events.append(text)


class _Plugin:
    def __init__(self):
        self.stops = 0

    def stop(self):
        self.stops += 1


def _runtime():
    server, tree = _Server(), _Tree()
    rt = RobotRuntime("a1", _Plugin(), _Ctx(), tree, server, RunLog())
    return rt, server, tree


def test_finished_robot_stays_idle_without_new_work():
    rt, server, tree = _runtime()
    rt.tick(0.0)
    assert rt.finished and rt.idle()
    rt.tick(0.1)
    assert tree.ticks == 1


def test_new_plan_after_finishing_resumes_the_tree():
    rt, server, tree = _runtime()
    rt.tick(0.0)
    server.version = 2                      # a teammate failed: the server reallocated its work
    assert rt.has_new_work() and not rt.idle()
    rt.tick(0.1)
    assert tree.ticks == 2 and rt.finished and rt.idle()
    assert any("resuming" in e for e in rt.ctx.events)


def test_failed_robot_does_not_resume():
    rt, server, tree = _runtime()
    rt.tick(0.0)
    rt.ctx.failed = True
    server.version = 2
    assert not rt.has_new_work()
    rt.tick(0.1)
    assert tree.ticks == 1
