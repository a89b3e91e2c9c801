"""
What the node asks of the operating system for its tick thread (the `realtime.*` parameters).

As ros2_control offers them: SCHED_FIFO for the tick thread, pinning it to one CPU, and locking
the process memory. Each is optional; where the OS refuses one the node runs on without it and
says so in one line that names the parameter, the value and what would allow it.

Like ros2_control's controller_manager, the node tries SCHED_FIFO `DEFAULT_PRIORITY` for its
tick thread by default (and one below it for the planning thread, so that a tick always preempts
planning). A refusal of the default is an INFO line, not a warning: the node runs as it would
with `realtime.priority:=0`.
"""

import ctypes
import errno
import os

from ..settings import DEFAULT_PRIORITY

MCL_CURRENT, MCL_FUTURE = 1, 2


def planning_priority(tick_priority):
    """Return the planning thread's SCHED_FIFO priority: one below the tick's (0: normal)."""
    return max(tick_priority - 1, 0)


def check_cpu(cpu):
    """Return None if the tick thread may be pinned to `cpu` (-1: no pinning), else why not."""
    if cpu < 0:
        return None
    allowed = sorted(os.sched_getaffinity(0))
    if cpu not in allowed:
        return (f'realtime.cpu: {cpu} is not a CPU this process may run on; allowed: -1 (any) '
                f'or one of {", ".join(map(str, allowed))}')
    return None


def configure_thread(priority, cpu, thread='tick thread'):
    """Apply priority and pinning to the calling thread; return the refusals (none: all set)."""
    refusals = []
    if cpu >= 0:
        try:
            os.sched_setaffinity(0, {cpu})
        except OSError as error:
            refusals.append(f'realtime.cpu: {cpu} refused by the OS ({error.strerror}); the '
                            f'{thread} runs on any CPU')
    if priority > 0:
        refusal = set_fifo(priority)
        if refusal is not None:
            refusals.append(
                f'realtime.priority: SCHED_FIFO {priority} refused by the OS ({refusal}); the '
                f'{thread} runs with the normal scheduler. Allowed with CAP_SYS_NICE or an '
                f'rtprio limit of at least {priority} (/etc/security/limits.conf); '
                f'realtime.priority:=0 does not ask')
    return refusals


def refusal_is_a_fault(refusal, priority):
    """Whether a refusal deserves a warning: not when it refuses the priority asked by default."""
    return not (refusal.startswith('realtime.priority') and priority == DEFAULT_PRIORITY)


def set_fifo(priority):
    """Put the calling thread under SCHED_FIFO `priority`; return None or the OS's reason."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as error:
        return getattr(error, 'strerror', None) or str(error)
    return None


def thread_policy():
    """Return (policy name, priority, CPUs) of the calling thread, for the log."""
    policy = os.sched_getscheduler(0)
    names = {os.SCHED_OTHER: 'SCHED_OTHER', os.SCHED_FIFO: 'SCHED_FIFO',
             os.SCHED_RR: 'SCHED_RR'}
    return (names.get(policy, str(policy)), os.sched_getparam(0).sched_priority,
            sorted(os.sched_getaffinity(0)))


def lock_memory():
    """mlockall(MCL_CURRENT | MCL_FUTURE); return None or the warning saying why not."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.mlockall(MCL_CURRENT | MCL_FUTURE) == 0:
            return None
        code = ctypes.get_errno()
    except (OSError, AttributeError) as error:
        return f'realtime.lock_memory: mlockall is not available here ({error}); memory not locked'
    reason = os.strerror(code)
    hint = (' (allowed with CAP_IPC_LOCK or a memlock limit above the process size, '
            '/etc/security/limits.conf)' if code in (errno.EPERM, errno.ENOMEM) else '')
    return f'realtime.lock_memory: mlockall refused by the OS: {reason}{hint}; memory not locked'
