"""The render worker's "latest wins" coalescing (explorer.web.session.worker), with plain functions."""

from __future__ import annotations

import threading

import pytest

from explorer.web.session.worker import Worker


def test_a_burst_of_requests_computes_only_the_first_and_the_last():
    release = threading.Event()
    started = threading.Event()
    computed, delivered = [], []

    def work(job):
        computed.append(job)
        if job == 0:
            started.set()
            assert release.wait(10)
        return job * 10

    w = Worker(work, lambda job, result: delivered.append(result))
    try:
        w.submit(0)
        assert started.wait(10)
        for job in range(1, 11):            # while frame 0 computes, ten newer values arrive
            w.submit(job)
        assert w.pending
        release.set()
        assert w.wait_idle(10)
        assert computed == [0, 10] and delivered == [0, 100]
        assert (w.submitted, w.completed, w.dropped) == (11, 2, 9)
        assert not w.busy
    finally:
        w.close()


def test_tasks_run_once_in_order_before_a_waiting_frame():
    release, started = threading.Event(), threading.Event()
    order = []

    def work(job):
        if job == "first":
            started.set()
            assert release.wait(10)
        order.append(job)

    w = Worker(work, lambda job, result: None)
    try:
        w.submit("first")
        assert started.wait(10)
        w.submit("frame")
        a = w.call(lambda: order.append("task a") or 1)
        b = w.call(lambda: order.append("task b") or 2)
        release.set()
        assert (a.result(10), b.result(10)) == (1, 2)
        assert w.wait_idle(10)
        assert order == ["first", "task a", "task b", "frame"]
    finally:
        w.close()


def test_errors_are_reported_and_the_worker_keeps_serving():
    errors, results = [], []

    def work(job):
        if job == "bad":
            raise ValueError("bad scene")
        return job

    w = Worker(work, lambda job, result: results.append(result), lambda job, exc: errors.append(str(exc)))
    try:
        w.submit("bad")
        assert w.wait_idle(10)
        w.submit("good")
        assert w.wait_idle(10)
        assert errors == ["bad scene"] and results == ["good"]
        future = w.call(lambda: 1 / 0)
        with pytest.raises(ZeroDivisionError):
            future.result(10)
    finally:
        w.close()


def test_closed_worker_refuses_work():
    w = Worker(lambda job: job, lambda job, result: None)
    w.close()
    with pytest.raises(RuntimeError, match="closed"):
        w.submit(1)


def test_an_idle_job_waits_for_a_pause_and_the_newest_one_wins():
    """when_idle work (the insight cards) runs only once nothing arrived for its delay: frames
    that keep coming postpone it, a newer idle job replaces the older one, and it never runs
    while a frame waits."""
    order = []
    ran = threading.Event()

    def frame(job):
        order.append(f"frame {job}")
        ran.set()

    w = Worker(frame, lambda job, result: None)
    try:
        w.when_idle(lambda: order.append("idle old"), 1.0)
        for job in range(5):                        # each frame runs before the next arrives (a
            ran.clear()                             # condition, not a sleep): never quiet for 1 s
            w.submit(job)
            w.when_idle(lambda job=job: order.append(f"idle after {job}"), 1.0)
            assert ran.wait(10)
        assert not any(o.startswith("idle") for o in order)
        assert w.busy                               # the idle job still waits
        assert w.wait_idle(10)
        assert order == [f"frame {j}" for j in range(5)] + ["idle after 4"]
    finally:
        w.close()


def test_an_idle_job_that_fails_does_not_stop_the_worker():
    results = []
    w = Worker(lambda job: job, lambda job, result: results.append(result))
    try:
        w.when_idle(lambda: 1 / 0, 0.0)
        assert w.wait_idle(10)
        w.submit("still serving")
        assert w.wait_idle(10)
        assert results == ["still serving"]
        w.close()
        w.when_idle(lambda: results.append("after close"), 0.0)   # dropped, no error
        assert results == ["still serving"]
    finally:
        w.close()


def test_a_delayed_request_waits_its_delay_and_a_newer_one_replaces_it():
    """submit(job, delay): never started sooner; an idle job waits behind it; a newer request
    (with no delay) replaces it and runs at once."""
    import time

    started: list[tuple[object, float]] = []
    w = Worker(lambda job: started.append((job, time.monotonic())), lambda job, result: None)
    try:
        t0 = time.monotonic()
        w.submit("late", delay=0.2)
        w.when_idle(lambda: started.append(("idle", time.monotonic())), 0.0)
        assert w.wait_idle(10)
        assert [job for job, _ in started] == ["late", "idle"]
        assert started[0][1] - t0 >= 0.2
        started.clear()
        w.submit("replaced", delay=30.0)
        w.submit("now")
        assert w.wait_idle(10)
        assert [job for job, _ in started] == ["now"] and w.dropped == 1
    finally:
        w.close()
