"""Jobs submitted one at a time, results taken as they finish (exo_verify/parallel.py, JobQueue):
the queue a gain synthesis decides its next certification from."""

import os
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from exo_verify.parallel import JobQueue


def _square(x):
    return x * x


def _sleep_then(x, seconds):
    time.sleep(seconds)
    return x


def _fail(x):
    raise ValueError(f"bad job {x}")


def _pid(_):
    return os.getpid()


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_back_with_their_keys(workers):
    with JobQueue(workers=workers) as q:
        for i in range(5):
            q.submit(("sq", i), _square, i)
        assert q.running == 5
        got = dict(q.next_result() for _ in range(5))
        assert q.running == 0
    assert got == {("sq", i): i * i for i in range(5)}


def test_a_slow_job_does_not_hold_back_a_quick_one():
    with JobQueue(workers=2) as q:
        q.submit("slow", _sleep_then, "slow", 3.0)
        q.submit("quick", _sleep_then, "quick", 0.0)
        assert q.next_result() == ("quick", "quick")
        assert q.next_result() == ("slow", "slow")


def test_one_worker_runs_a_job_only_when_its_result_is_asked_for():
    with JobQueue(workers=1) as q:
        q.submit("a", _pid, 0)
        q.submit("b", _fail, 1)               # not run: nobody asks for it
        assert q.next_result() == ("a", os.getpid())
        q.abandon()
        assert q.running == 0
        with pytest.raises(RuntimeError, match="no job is running"):
            q.next_result()


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failing_job_raises_where_its_result_is_taken(workers):
    with JobQueue(workers=workers) as q:
        q.submit("x", _fail, 3)
        with pytest.raises(ValueError, match="bad job 3"):
            q.next_result()


def test_map_keeps_the_job_order_and_drops_results_abandoned_before():
    with JobQueue(workers=2) as q:
        q.submit("left over", _sleep_then, "late", 30.0)
        t0 = time.perf_counter()
        q.abandon()                         # its worker is replaced, so map does not wait for it
        assert q.map(_square, [(i,) for i in range(6)]) == [i * i for i in range(6)]
        assert time.perf_counter() - t0 < 25, "the abandoned job held a worker"
        assert q.running == 0


def test_close_does_not_wait_for_work_started_ahead():
    t0 = time.perf_counter()
    with JobQueue(workers=2) as q:
        q.submit("ahead", _sleep_then, "never used", 30.0)
        q.submit("used", _square, 4)
        while q.next_result()[0] != "used":
            pass
    assert time.perf_counter() - t0 < 25, "closing waited for the job started ahead"


def test_a_given_executor_is_used_and_left_open():
    with ThreadPoolExecutor(2) as ex:
        with JobQueue(ex, workers=2) as q:
            assert q.map(_square, [(2,), (3,)]) == [4, 9]
        assert ex.submit(_square, 5).result() == 25      # still usable: the queue did not shut it down
