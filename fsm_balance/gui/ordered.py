"""User actions reach the controller in the order the user made them.

viser runs a plain callback in its thread pool (32 workers) and awaits a coroutine on its event
loop, in message order. The panel's actions are sent from their callbacks, so with plain callbacks
two quick clicks could be sent in either order: a Push then a Next state arrived at the
controller as ``next, push`` (seen once in a full test run on this 2-core machine). Every callback
that sends something to the controller is therefore wrapped by :func:`in_order`; what it wraps
only reads widget values and queues one small message, so it never blocks the loop for long.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Any


def in_order(fn: Callable[[Any], None]) -> Callable[[Any], Awaitable[None]]:
    """``fn`` as a coroutine callback: viser awaits it on its event loop, in the order of the events."""

    async def callback(event: Any) -> None:
        fn(event)

    return callback
