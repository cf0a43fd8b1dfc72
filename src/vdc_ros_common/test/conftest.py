"""What the rclpy tests of vdc_ros_common share: fresh contexts, and ``spin_until``."""

import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest


def _fresh_context() -> Iterator[Any]:
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


@pytest.fixture
def context() -> Iterator[Any]:
    """An initialised rclpy context of the test's own, shut down after it."""
    yield from _fresh_context()


@pytest.fixture
def second_context() -> Iterator[Any]:
    """Another one: a DDS participant of its own, as a node of another process has."""
    yield from _fresh_context()


def _spin_until(executor: Any, done: Callable[[], bool], timeout_s: float = 10.0) -> None:
    end = time.monotonic() + timeout_s
    while not done():
        assert time.monotonic() < end, 'timed out'
        executor.spin_once(timeout_sec=0.05)


@pytest.fixture
def spin_until() -> Callable[..., None]:
    """``spin_until(executor, done)``: spin_once until ``done()`` (a failed assertion, not a
    hang, after ``timeout_s``)."""
    return _spin_until
