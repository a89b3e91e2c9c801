"""realtime.*, pure: CPU pinning, one thread's scheduling, which refusal is a fault."""

import os
import threading

from saddle_planner.node import realtime


def test_cpu_pinning_is_checked_against_the_cpus_this_process_may_use():
    allowed = sorted(os.sched_getaffinity(0))
    assert realtime.check_cpu(-1) is None and realtime.check_cpu(allowed[0]) is None
    problem = realtime.check_cpu(max(allowed) + 1)
    assert problem.startswith(f'realtime.cpu: {max(allowed) + 1} is not a CPU')
    assert ', '.join(map(str, allowed)) in problem


def test_thread_scheduling_applies_to_that_thread_alone_or_says_why_not():
    result = {}

    def worker():
        result['warnings'] = realtime.configure_thread(5, sorted(os.sched_getaffinity(0))[0])
        result['policy'] = realtime.thread_policy()
    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert realtime.thread_policy()[0] == 'SCHED_OTHER'          # this thread is untouched
    if result['warnings']:
        assert all(w.startswith('realtime.') and 'refused by the OS' in w
                   for w in result['warnings'])
    else:
        assert result['policy'][:2] == ('SCHED_FIFO', 5)


def test_only_a_refusal_of_the_default_priority_is_not_a_fault():
    refused = 'realtime.priority: SCHED_FIFO {} refused by the OS (Operation not permitted)'
    assert not realtime.refusal_is_a_fault(refused.format(50), realtime.DEFAULT_PRIORITY)
    assert realtime.refusal_is_a_fault(refused.format(10), 10)
    assert realtime.refusal_is_a_fault('realtime.cpu: 3 refused by the OS', 50)
    assert realtime.planning_priority(50) == 49 and realtime.planning_priority(1) == 0
    assert realtime.planning_priority(0) == 0
