"""
The planning thread: plans the segment after each one the tick's playhead enters.

The tick thread never plans. When its playhead moves into the next segment it hands that segment
over through a SimpleQueue (a C-level put that never waits on a lock the planner holds); this
thread takes the planner's lock and plans the segment after it, which the tick then finds in the
planner's next plan. Commands plan under the same lock on the executor's thread.
"""

import queue
import threading


class PlanAhead:
    """Feed `planner.handle()` from a queue on its own thread; see module docstring."""

    def __init__(self, planner, lock, on_error, name='saddle_planner_plan', on_planned=None,
                 on_start=None):
        self.planner, self.lock, self.on_error = planner, lock, on_error
        self.on_planned = on_planned        # called (outside the lock) after each hand-over
        self.on_start = on_start            # called once on the thread, before it plans
        self.errors = 0
        self._entered = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def notify(self, event):
        """Pass on a Playhead event (from the tick thread; never blocks)."""
        self._entered.put(event)

    def stop(self, timeout=2.0):
        """Finish the hand-over under way and end the thread."""
        self._entered.put(None)
        if self._thread is not threading.current_thread():
            self._thread.join(timeout)

    @property
    def alive(self):
        """Whether the thread is running."""
        return self._thread.is_alive()

    def _run(self):
        if self.on_start is not None:
            self.on_start()
        while True:
            events = [self._entered.get()]
            while True:                             # whatever else has arrived meanwhile
                try:
                    events.append(self._entered.get_nowait())
                except queue.Empty:
                    break
            if None in events:
                return
            # A segment entry is superseded by a later one; late-start times by a later time.
            last_segment = max((i for i, e in enumerate(events) if not isinstance(e, float)),
                               default=-1)
            later = [e for e in events[last_segment + 1:] if isinstance(e, float)]
            wanted = ([events[last_segment]] if last_segment >= 0 else []) + later[-1:]
            for event in wanted:
                try:
                    with self.lock:
                        self.planner.handle(event)
                    if self.on_planned is not None:
                        self.on_planned()
                except Exception as error:         # the tick holds the step's end; say why
                    self.errors += 1
                    self.on_error(error)
