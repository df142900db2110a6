"""Lockstep delivery: after each publish instant of the sim, every message published in the
executor reaches every subscription in it, and every reply reaches the sim, before the
physics steps on.

The nodes in the loop are tracked: each publisher's ``publish`` is wrapped to count what it
sends, each subscription's callback to count what it takes, each timer's callback to count
that it ran. :meth:`Lockstep.settle` spins the executor until every tracked subscription has
taken all that was sent on its topic and no tracked timer is due.

A deferred publisher (the sim's /clock) holds its messages back until everything else sent
at that instant has been taken: each publish instant, the nodes first take the sim's data
(and the sim their replies), then the new time, then their timers run and the sim takes
what those send. So a node's timer sees the data of the instant it fires at, every run: the
loop is deterministic, message for message, for nodes whose behaviour depends only on sim
time and what they receive.
"""

from __future__ import annotations

import inspect
import time
from collections import defaultdict
from typing import Callable

from rclpy.executors import Executor
from rclpy.node import Node

from vibro_ros.testing.isolation import HarnessError

IGNORED_TOPICS = ("/rosout", "/parameter_events")


def spin_until(executor: Executor, predicate: Callable[[], bool], timeout: float,
               step: float = 0.01) -> bool:
    """Spin ``executor`` until ``predicate()`` is true; False after ``timeout`` [s] wall."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=step)
    return True


def wait_matched(executor: Executor, endpoint, count: int, timeout: float) -> bool:
    """Spin until a publisher sees ``count`` subscriptions, or a subscription ``count``
    publishers (discovery done); False after ``timeout`` [s] wall."""
    if hasattr(endpoint, "get_subscription_count"):
        matched = endpoint.get_subscription_count
    else:
        matched = endpoint.get_publisher_count
    return spin_until(executor, lambda: matched() >= count, timeout)


class Lockstep:
    """Counts what the tracked nodes send and take; ``settle()`` waits until all is taken."""

    def __init__(self, executor: Executor, wall_timeout: float) -> None:
        self.executor = executor
        self.wall_timeout = wall_timeout
        self.nodes: list[Node] = []
        self.sent: dict[str, int] = defaultdict(int)      # topic -> messages published
        self.taken: dict[int, int] = {}                   # id(subscription) -> messages taken
        self._subs: dict[str, list] = defaultdict(list)   # topic -> tracked subscriptions
        self._pubs: dict[str, list] = defaultdict(list)
        self._wrapped: set[int] = set()
        self._timers: list = []
        self._release: list[tuple[Callable, list]] = []   # (publish, messages held back)
        self.callbacks = 0                                # tracked callbacks run so far

    def track(self, node: Node) -> None:
        """Follow ``node``'s endpoints and timers (also those it creates later)."""
        if node not in self.nodes:
            self.nodes.append(node)
        self.refresh()

    def refresh(self) -> None:
        """Wrap the endpoints created since the last call and wait until they are matched."""
        fresh = []
        for node in self.nodes:
            for pub in node.publishers:
                if id(pub) not in self._wrapped and pub.topic_name not in IGNORED_TOPICS:
                    self._wrap_publisher(pub)
                    fresh.append(pub)
            for sub in node.subscriptions:
                if id(sub) not in self._wrapped and sub.topic_name not in IGNORED_TOPICS:
                    self._wrap_subscription(sub)
                    fresh.append(sub)
            for timer in node.timers:
                if id(timer) not in self._wrapped:
                    self._wrap_timer(timer)
        if fresh:
            self._wait_matched()

    def defer(self, pub) -> None:
        """Hold ``pub``'s messages back until the rest of an instant is taken (the clock)."""
        held: list = []
        self._release.append((pub.publish, held))

        def deferred_publish(msg) -> None:
            held.append(msg)

        pub.publish = deferred_publish

    def _wrap_publisher(self, pub) -> None:
        topic, publish, sent = pub.topic_name, pub.publish, self.sent

        def counted_publish(msg) -> None:
            sent[topic] += 1
            publish(msg)

        pub.publish = counted_publish
        self._pubs[topic].append(pub)
        self._wrapped.add(id(pub))

    def _wrap_subscription(self, sub) -> None:
        key, callback = id(sub), sub.callback
        # Messages sent before this subscription was matched never reach it.
        self.taken[key] = self.sent[sub.topic_name]
        sub.callback = self._counting(callback, lambda: self._took(key))
        self._subs[sub.topic_name].append(sub)
        self._wrapped.add(key)

    def _took(self, key: int) -> None:
        self.taken[key] += 1

    def _wrap_timer(self, timer) -> None:
        timer.callback = self._counting(timer.callback, lambda: None)
        self._timers.append(timer)
        self._wrapped.add(id(timer))

    def _counting(self, callback: Callable, count: Callable[[], None]) -> Callable:
        def counted(*args):
            count()
            self.callbacks += 1
            return callback(*args)

        async def counted_async(*args):
            count()
            self.callbacks += 1
            return await callback(*args)

        return counted_async if inspect.iscoroutinefunction(callback) else counted

    def _wait_matched(self) -> None:
        for topic, subs in self._subs.items():
            pubs = self._pubs.get(topic, [])
            for endpoint, count in [(s, len(pubs)) for s in subs] + [(p, len(subs)) for p in pubs]:
                if not wait_matched(self.executor, endpoint, count, self.wall_timeout):
                    raise HarnessError(
                        f"{topic}: {type(endpoint).__name__.lower()} matched "
                        f"{self._matched(endpoint)} of the {count} endpoints of the test on "
                        f"that topic after {self.wall_timeout:g} s (QoS incompatible?)")

    @staticmethod
    def _matched(endpoint) -> int:
        if hasattr(endpoint, "get_subscription_count"):
            return endpoint.get_subscription_count()
        return endpoint.get_publisher_count()

    def pending(self) -> list[str]:
        """Subscriptions that have not yet taken everything sent on their topic."""
        return [f"{sub.topic_name} ({self.taken[id(sub)]} of {self.sent[topic]})"
                for topic, subs in self._subs.items() for sub in subs
                if self.taken[id(sub)] < self.sent[topic]]

    def settle(self) -> None:
        """Spin until everything sent is taken, the held-back messages too, and no timer of
        the tracked nodes is due.

        Raises :class:`HarnessError` naming the subscriptions still waiting after
        ``wall_timeout`` [s] (a subscription whose queue depth is smaller than a burst
        published at once loses messages)."""
        deadline = time.monotonic() + self.wall_timeout
        spin = self.executor.spin_once
        while True:
            if self._all_taken():
                if any(held for _, held in self._release):
                    self._release_held()
                    continue
                if not any(timer.is_ready() for timer in self._timers):
                    return
                spin(timeout_sec=0.0)
                continue
            if time.monotonic() > deadline:
                raise HarnessError("messages not delivered after "
                                   f"{self.wall_timeout:g} s: " + ", ".join(self.pending()))
            spin(timeout_sec=0.001)

    def _release_held(self) -> None:
        for publish, held in self._release:
            messages = list(held)
            held.clear()
            for msg in messages:
                publish(msg)

    def _all_taken(self) -> bool:
        taken, sent = self.taken, self.sent
        return all(taken[id(sub)] >= sent[topic]
                   for topic, subs in self._subs.items() for sub in subs)
