"""``LeanExecutor``: rclpy's single-threaded semantics over one cached wait set.

rclpy's ``SingleThreadedExecutor`` rebuilds its wait set on every wakeup (an ``ExitStack``
entering every handle, a new ``rcl_wait_set_t``) and runs each ready callback as a
``Task`` wrapping two coroutines. On this machine that is about 0.2 ms of Python per
callback, against 0.01 ms for the callback of the lock-step controller itself
(``bench/bench_lockstep.py``, ``bench/bench_pingpong.py``). This executor keeps the
entities' wait set from one wakeup to the next (it is rebuilt only when the nodes'
entities change) and calls the callbacks directly, in rclpy's order: waitables, then per
node timers, subscriptions, guard conditions, clients, services; one take per ready entity
per wakeup, as rclpy does.

**QoS events are polled**, every ``event_period`` (0.1 s) instead of on every wakeup. rclpy
gives each publisher and subscription event handlers (incompatible QoS, incompatible
type), each a Python waitable that ``add_to_wait_set`` and ``is_ready`` visit on every
wakeup. Polling them instead cut the composed lock-step loop's CPU per tick from 0.43 to
0.31 ms (``bench/bench_lockstep.py``, back to back on one machine). An event is a status that
stays set until it is taken, so polling loses none, it delays its callback (a warning in
the log) by at most ``event_period``. Between polls the wait is capped at the next poll,
so a node with nothing else to wait for still sees its events. ``event_period=0`` visits
them on every wakeup, as rclpy does.

**A timer can be met by spinning** (``spin_margin`` > 0, ``realtime.spin_margin``): the wait
ends ``spin_margin`` before the nearest timer on the wall clock (system or steady time,
not simulated time), and the rest is a busy poll: waits of zero timeout, one after
another, which take a message arriving meanwhile as a sleeping wait would. The timer's
callback then no longer waits for the timer interrupt and for the CPU's exit from idle,
which on this virtual machine is where the 99th percentile of a sleeping thread's
lateness comes from: a SCHED_FIFO 99 thread sleeping to 1 ms deadlines woke 0.08-0.22 ms
late (p99) sleeping, 0.00-0.03 ms with 0.3 ms of spin, idle and under the background load
(docs/realtime.md). The price is the spin's CPU, ``spin_margin`` per timer period, on the
node's thread.

**Intra-process delivery** (``intra_process=True``, ``realtime.intra_process``): a message
between two of its nodes is a direct call, queued and run before the next wait, while no
subscriber elsewhere is matched (``vdc_ros_common.intra_process``); at most
``LOCAL_BUDGET`` of such calls run between two polls of the wait set, so timers, services
and a shutdown are served meanwhile.

What it does not do, and where that matters:

* **Callback groups** are not consulted: one thread runs every callback, so a mutually
  exclusive group can never be busy. A reentrant group gains nothing from it either.
* **Coroutine callbacks** (``async def``) are handed to rclpy's ``Task`` machinery
  (``create_task``) and stepped once per wakeup, so an ``await`` on a service's future
  works. The suite's own nodes have none; the tools that await (``ros2 param`` on the
  other end, the probes) are served as ordinary service requests.
* **Handles are not guarded** by their ``Destroyable`` context during the wait: an entity
  is destroyed only by a callback in this thread (``destroy_timer``), after which the
  next wakeup notices the changed entity list and rebuilds. Destroying a node's entities
  from another thread while it spins is not supported.

Shutdown is rclpy's: the context's shutdown (Ctrl-C, ``rclpy.try_shutdown``) wakes the
wait and ends ``spin`` with ``ExternalShutdownException``; ``shutdown()`` ends it with
``ShutdownException`` (caught by ``spin``).

**A stop that needs no other thread** (``stop_requested``, SCHED_FIFO). rclpy's signal
handler hands the context's shutdown to a thread of its own; in a process at SCHED_FIFO
that thread has the loop's priority and CPU, and a loop that never sleeps (a tick longer
than its period, the spin before a timer) keeps it from ever running: Ctrl-C and SIGTERM
then did nothing until ``ros2 launch`` sent SIGKILL. So the spin also asks
``stop_requested`` (``node_main`` passes "a signal was received", which Python's handler
counts in the main thread, between two bytecodes of the loop itself) before and after
every wait, and no wait lasts longer than ``MAX_WAIT_NS`` (0.1 s): the main thread looks
at the flag by itself. And a wakeup that will not sleep (a poll, or a timer already due)
first yields the CPU (``sched_yield``) to the threads of its priority: the DDS receive
threads that take the valve commands and the acknowledgements, and rclpy's signal thread.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from typing import Any

from rclpy.clock import ClockType
from rclpy.context import Context
from rclpy.event_handler import EventHandler
from rclpy.executors import (
    Executor,
    ExternalShutdownException,
    ShutdownException,
    TimeoutObject,
)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.waitable import NumberOfEntities

from vdc_ros_common.intra_process import LocalQueue, Route, build_routes

_NS_PER_S = 1_000_000_000
#: How often the QoS event handlers are put into the wait set and checked [s].
EVENT_PERIOD = 0.1
#: The longest run of intra-process deliveries between two polls of the wait set [s].
LOCAL_BUDGET = 1e-3
#: The longest single wait with ``stop_requested`` [ns]: the spin looks at it (a signal the
#: main thread's handler counted) at least this often, even when nothing wakes the wait.
MAX_WAIT_NS = 100_000_000


class _Entities:
    """One snapshot of the nodes' entities, with their wait set."""

    def __init__(self, nodes: list[Node], guards: list[Any], context: Context) -> None:
        self.waitables: list[Any] = []
        self.timers: list[Any] = []
        self.subscriptions: list[Any] = []
        self.guards: list[Any] = []
        self.clients: list[Any] = []
        self.services: list[Any] = []
        for node in nodes:
            self.waitables.extend(node.waitables)
            self.timers.extend(node.timers)
            self.subscriptions.extend(node.subscriptions)
            self.guards.extend(node.guards)
            self.clients.extend(node.clients)
            self.services.extend(node.services)
        executor_guards = [g for g in guards if g is not None]
        count = NumberOfEntities(len(self.subscriptions),
                                 len(self.guards) + len(executor_guards), len(self.timers),
                                 len(self.clients), len(self.services))
        for waitable in self.waitables:
            count += waitable.get_num_entities()
        ws = self.wait_set = _rclpy.WaitSet(
            count.num_subscriptions, count.num_guard_conditions, count.num_timers,
            count.num_clients, count.num_services, count.num_events, context.handle)
        # What fill() adds on every wakeup: each adder with its handles, taken once here.
        self.adders = [(add, [e.handle for e in entities]) for add, entities in (
            (ws.add_subscription, self.subscriptions),
            (ws.add_guard_condition, self.guards + executor_guards),
            (ws.add_timer, self.timers), (ws.add_client, self.clients),
            (ws.add_service, self.services))]
        self.signature = signature(nodes, guards)
        #: The waitables without the QoS event handlers (visited between event polls).
        self.no_events = [w for w in self.waitables if not isinstance(w, EventHandler)]
        self.has_events = len(self.no_events) != len(self.waitables)

    def fill(self, events: bool) -> list[Any]:
        """Put every entity into the (cleared) wait set; the event handlers if ``events``.

        Returns:
            the waitables put in, in the nodes' order.
        """
        ws = self.wait_set
        ws.clear_entities()
        for add, handles in self.adders:
            for handle in handles:
                add(handle)
        waitables = self.waitables if events else self.no_events
        for waitable in waitables:
            waitable.add_to_wait_set(ws)
        return waitables


def wall_timer_due_ns(timers: list[Any]) -> int | None:
    """Nanoseconds until the nearest timer on the wall clock is due (None: no such timer).

    Cancelled timers and timers on a ROS clock that runs simulated time do not count:
    their due time says nothing about the wall clock.
    """
    due: int | None = None
    for tmr in timers:
        clock = tmr.clock
        if clock.clock_type == ClockType.ROS_TIME and clock.ros_time_is_active:
            continue
        left = tmr.handle.time_until_next_call()
        if left is not None and (due is None or left < due):
            due = left
    return due


def signature(nodes: list[Node], guards: list[Any]) -> tuple[int, ...]:
    """How many entities of each kind ``nodes`` have, and which executor guards there are.

    Creating an entity wakes the executor (rclpy's ``Node._wake_executor``), which then
    rebuilds (``LeanExecutor.wake``); destroying a timer, client, service or guard does
    not, but changes a count.
    The counts read rclpy 7.1's lists directly: building the snapshot's identity tuple on
    every wakeup cost 2 % of a ping-pong's CPU.
    """
    out = [id(g) for g in guards]
    for node in nodes:
        out += (id(node), len(node._subscriptions), len(node._timers), len(node._guards),
                len(node._clients), len(node._services), len(node._Node__waitables),
                len(node._publishers))
    return tuple(out)


class LeanExecutor(Executor):
    """Single-threaded executor with a cached wait set and direct callback calls."""

    #: rclpy's ``Executor.__del__`` reads it, also when ``__init__`` failed before setting
    #: it (built on a context a signal had just shut down): None then, not AttributeError.
    _sigint_gc = None

    def __init__(self, *, context: Context | None = None,
                 event_period: float = EVENT_PERIOD, spin_margin: float = 0.0,
                 intra_process: bool = False,
                 stop_requested: Callable[[], bool] | None = None) -> None:
        """Build the executor.

        Args:
            context: rclpy's (the default context if None).
            event_period: how often the QoS event handlers are checked [s]; 0: on every
                wakeup.
            spin_margin: how long before a wall-clock timer is due the wait ends and
                zero-timeout polls take over [s]; 0: the wait lasts until the timer.
            intra_process: deliver messages between its nodes by direct call
                (``vdc_ros_common.intra_process``).
            stop_requested: asked before and after every wait; True ends the spin as the
                context's shutdown does (``ExternalShutdownException``). For a stop that
                must not depend on another thread running (``MAX_WAIT``).
        """
        super().__init__(context=context)
        self.stop_requested = stop_requested
        self.event_period = event_period
        self.intra_process = intra_process
        self._local = LocalQueue()
        #: The most time intra-process deliveries run between two polls of the wait set [s].
        self.local_budget = LOCAL_BUDGET
        self._routes: list[Route] = []
        self._thread = threading.get_ident()
        self.spin_margin_ns = int(round(spin_margin * _NS_PER_S))
        self._events_due = 0.0  # [s, monotonic] the next QoS event poll
        self._entities: _Entities | None = None
        self._rebuild = True  # wake(): a node created an entity
        # Held while a wakeup runs: shutdown() from another thread destroys the guards only
        # once the wait that holds their handles has returned (they are not Destroyable-
        # guarded here).
        self._busy = threading.RLock()
        #: Wakeups and callbacks run (for the benchmarks) [-].
        self.wakeups = 0
        self.callbacks = 0
        #: Zero-timeout polls made before a timer (``spin_margin``) [-].
        self.spins = 0
        #: Callbacks called from the intra-process queue (part of ``callbacks``) [-].
        self.local_calls = 0
        #: Yield the CPU (``sched_yield``) before a wait that cannot sleep because a timer
        #: is already due; ``node_main`` sets it for a process at SCHED_FIFO.
        self.yield_when_behind = False

    def spin(self) -> None:
        """Run callbacks until the context shuts down or ``shutdown()`` is called."""
        stop = self.stop_requested
        try:
            while self._context.ok() and not self._is_shutdown:
                if stop is not None and stop():
                    raise ExternalShutdownException()
                self.spin_once()
        except ShutdownException:
            pass

    def wake(self) -> None:
        """A node created an entity (``Node._wake_executor``): rebuild, and wake the wait."""
        self._rebuild = True
        super().wake()

    def remove_node(self, node: Node) -> None:
        """Stop spinning ``node``; its publishers get their own ``publish`` back.

        Direct deliveries still queued for its subscriptions are dropped: it runs no more
        callbacks here.
        """
        self._uninstall_routes()
        gone = {id(sub.callback) for sub in node.subscriptions}
        if gone:
            self._local.drop(gone)
        self._rebuild = True
        super().remove_node(node)

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        """Stop: wake the spin, wait for its wakeup to end (``None``: as long as it takes).

        Returns:
            False if a wakeup was still running when ``timeout_sec`` expired.
        """
        with self._shutdown_lock:
            self._is_shutdown = True
            if self._guard is not None:
                self._guard.trigger()
        if timeout_sec is None or timeout_sec < 0:
            acquired = self._busy.acquire()
        else:
            acquired = self._busy.acquire(timeout=timeout_sec) if timeout_sec > 0 else (
                self._busy.acquire(blocking=False))
        if not acquired:
            return False
        try:
            self._uninstall_routes()
            return super().shutdown(timeout_sec)
        finally:
            self._busy.release()

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait (``None``: forever; 0: not at all) and run every entity that is ready.

        Raises:
            ExternalShutdownException: the context was shut down.
            ShutdownException: ``shutdown()`` was called.
        """
        self._run_once(timeout_sec)

    def spin_once_until_future_complete(self, future: Any,
                                        timeout_sec: float | TimeoutObject | None = None
                                        ) -> None:
        """As ``spin_once`` (the future is completed by a callback or task it runs)."""
        if isinstance(timeout_sec, TimeoutObject):
            timeout_sec = timeout_sec.timeout
        self._run_once(timeout_sec)

    def _snapshot(self) -> _Entities:
        """The cached entities, rebuilt if a node gained or lost one."""
        nodes = self.get_nodes()
        guards = [self._guard, self._sigint_gc]
        cached = self._entities
        if self._rebuild or cached is None or cached.signature != signature(nodes, guards):
            cached = self._entities = _Entities(nodes, guards, self._context)
            self._rebuild = False
            if self.intra_process:
                self._install_routes(nodes)
        return cached

    def _install_routes(self, nodes: list[Node]) -> None:
        """Routes for the nodes' publishers as they are now (a switch to DDS is kept)."""
        on_dds = {id(route.publisher) for route in self._routes if route.dds}
        self._uninstall_routes()
        self._routes = build_routes(nodes, self._local, self._thread, on_dds)
        for route in self._routes:
            route.install()

    def intra_process_report(self) -> str | None:
        """One line on the routes with local subscriptions: by direct call or on DDS."""
        local = sorted((r for r in self._routes if r.callbacks),
                       key=lambda r: r.publisher.topic_name)
        if not local:
            return None
        direct = [f'{r.publisher.topic_name} ({r.direct})' for r in local if not r.dds]
        dds = [r.publisher.topic_name for r in local if r.dds]
        return ('intra-process: by direct call (messages) ' + (', '.join(direct) or 'none')
                + '; on DDS, subscribed elsewhere: ' + (', '.join(dds) or 'none'))

    def _uninstall_routes(self) -> None:
        for route in self._routes:
            route.uninstall()
        self._routes = []

    def _deliver_local(self) -> None:
        """Call the queued intra-process deliveries, for up to ``LOCAL_BUDGET``.

        The callbacks queue more (a lock-step tick is a chain of them); the budget bounds
        how long the wait set, with its timers and services, goes unpolled.
        """
        queue = self._local
        context = self._context
        deadline = time.monotonic() + self.local_budget
        while queue:
            callback, msg = queue.pop()
            self.local_calls += 1
            self._call(callback, msg)
            if time.monotonic() >= deadline or not context.ok() or self._is_shutdown:
                return

    def _run_once(self, timeout_sec: float | None) -> None:
        thread = threading.get_ident()
        if thread != self._thread:  # routes tell the spinning thread from others
            self._thread = thread
            self._rebuild = True
        with self._busy:
            self._wake_and_run(timeout_sec)

    def _wake_and_run(self, timeout_sec: float | None) -> None:
        if self._is_shutdown:
            raise ShutdownException()
        self._run_tasks()
        entities = self._snapshot()
        if self._local:
            self._deliver_local()
            self._raise_if_stopped()
        now = time.monotonic()
        poll = now >= self._events_due
        if poll:
            self._events_due = now + self.event_period
        waitables = entities.fill(poll)
        ws = entities.wait_set
        timeout_ns = -1 if timeout_sec is None or timeout_sec < 0 else int(
            timeout_sec * _NS_PER_S)
        if not poll and entities.has_events:  # wake for the next poll at the latest
            due = max(0, int((self._events_due - now) * _NS_PER_S))
            timeout_ns = due if timeout_ns < 0 else min(timeout_ns, due)
        if self._local:  # deliveries still queued: a poll, not a wait
            timeout_ns = 0
        elif self.spin_margin_ns:
            timeout_ns = self._spin_to_timer(entities.timers, timeout_ns)
        if self.stop_requested is not None and not 0 <= timeout_ns <= MAX_WAIT_NS:
            timeout_ns = MAX_WAIT_NS  # a stop comes in with no thread to wake the wait
        if timeout_ns == 0 or self._behind(entities.timers):
            # No sleep in this wakeup: threads of the same SCHED_FIFO priority (the DDS
            # receive threads, rclpy's signal thread) get the CPU now, not never.
            os.sched_yield()
        ws.wait(timeout_ns)
        self._raise_if_stopped()
        self.wakeups += 1
        for waitable in waitables:
            if waitable.is_ready(ws):
                for future in waitable._futures:
                    future._set_executor(self)
                self._call(waitable.execute, waitable.take_data())
        ready = ws.get_ready_entities('timer')
        if ready:
            for tmr in entities.timers:
                # is_timer_ready: rclpy's workaround for cancelled timers reported ready.
                if tmr.handle.pointer in ready and tmr.handle.is_timer_ready():
                    tmr.handle.call_timer()
                    self._call(tmr.callback)
        ready = ws.get_ready_entities('subscription')
        if ready:
            held = self._local.held  # behind their queued direct deliveries: not yet
            for sub in entities.subscriptions:
                if sub.handle.pointer in ready and not (held and id(sub.callback) in held):
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                    if taken is None:
                        continue
                    if sub._callback_type is sub.CallbackType.MessageOnly:
                        self._call(sub.callback, taken[0])
                    else:
                        self._call(sub.callback, *taken)
        ready = ws.get_ready_entities('guard_condition')
        if ready:
            for gc in entities.guards:
                if gc.handle.pointer in ready and gc.callback is not None:
                    self._call(gc.callback)
        ready = ws.get_ready_entities('client')
        if ready:
            for cli in entities.clients:
                if cli.handle.pointer in ready:
                    self._take_response(cli)
        ready = ws.get_ready_entities('service')
        if ready:
            for srv in entities.services:
                if srv.handle.pointer in ready:
                    request, header = srv.handle.service_take_request(srv.srv_type.Request)
                    if header is None:
                        continue
                    response = srv.callback(request, srv.srv_type.Response())
                    srv.send_response(response, header)
                    self.callbacks += 1

    def _raise_if_stopped(self) -> None:
        """End the spin if ``shutdown()`` was called or the context shut down.

        Raises:
            ShutdownException: ``shutdown()`` was called.
            ExternalShutdownException: the context was shut down.
        """
        if self._is_shutdown:
            raise ShutdownException()
        if not self._context.ok():
            raise ExternalShutdownException()
        stop = self.stop_requested
        if stop is not None and stop():
            raise ExternalShutdownException()

    def _behind(self, timers: list[Any]) -> bool:
        """A wall-clock timer is already due: the wait returns at once (the loop is late).

        Only looked at under SCHED_FIFO (``yield_when_behind``), where a thread that never
        sleeps keeps every thread of its priority on its CPU from running.
        """
        if not self.yield_when_behind:
            return False
        due = wall_timer_due_ns(timers)
        return due is not None and due <= 0

    def _spin_to_timer(self, timers: list[Any], timeout_ns: int) -> int:
        """The wait's timeout with ``spin_margin``: end it early, or poll up to the timer.

        With the nearest wall-clock timer due in d > 0 [ns] and d within ``timeout_ns``:
        for d > margin the wait ends at d - margin; for d <= margin the wait is of zero, so
        that the spin loop comes straight back here (a busy wait that still takes every
        message arriving meanwhile: the plant's valve command of this period is applied
        before its tick, as it would be sleeping). Otherwise ``timeout_ns`` as it was.
        """
        due = wall_timer_due_ns(timers)
        if due is None or due <= 0 or 0 <= timeout_ns < due:
            return timeout_ns
        if due > self.spin_margin_ns:
            return due - self.spin_margin_ns
        self.spins += 1
        return 0

    def _take_response(self, cli: Any) -> None:
        """A service response: complete the future of its request (rclpy's ``_take_client``)."""
        header, response = cli.handle.take_response(cli.srv_type.Response)
        if header is None:
            return
        try:
            future = cli.get_pending_request(header.request_id.sequence_number)
        except KeyError:
            return  # the request was cancelled
        future._set_executor(self)
        future.set_result(response)
        self.callbacks += 1

    def _call(self, callback: Callable[..., Any], *args: Any) -> None:
        """Call a callback; a coroutine it returns becomes a task (stepped each wakeup)."""
        self.callbacks += 1
        result = callback(*args)
        if result is not None and hasattr(result, 'send'):
            self.create_task(result)

    def _run_tasks(self) -> None:
        """Step the pending tasks (coroutine callbacks, futures' done callbacks) once."""
        if not self._tasks:
            return
        with self._tasks_lock:
            tasks, self._tasks = self._tasks, []
        pending = []
        for entry in tasks:
            task = entry[0]
            if not task.done():
                task()
            if not task.done():
                pending.append(entry)
            else:
                task.result()  # re-raises what the task raised
        if pending:
            with self._tasks_lock:
                self._tasks[:0] = pending
