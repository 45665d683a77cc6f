"""Where the panel may listen: loopback unless the user explicitly asks for another address.

The panel can move the robot (push it, change task targets, force transitions), so by
default it binds 127.0.0.1 only. Any other address has to come from an explicit ``--host``,
goes through :func:`resolve_host`, which prints a WARNING, and is remembered as allowed;
:class:`~fsm_balance.gui.panel.Panel` refuses to bind a non-loopback address that did not
(:func:`check_bind`). viser itself defaults to 0.0.0.0, so the panel always passes a host.
"""

from __future__ import annotations

import ipaddress
import socket
import sys

from fsm_balance.errors import FsmBalanceError

DEFAULT_HOST = "127.0.0.1"

_explicit_hosts: set[str] = set()  # non-loopback hosts a user asked for with --host


class PanelError(FsmBalanceError):
    """The panel cannot start (address not allowed, port in use, ...)."""


def is_loopback(host: str) -> bool:
    """True when every address ``host`` names is a loopback address (127.0.0.0/8, ::1)."""
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        pass
    try:
        infos = socket.getaddrinfo(host, None)
    except OSError:
        return False
    addresses = {info[4][0] for info in infos}
    return bool(addresses) and all(ipaddress.ip_address(a.split("%")[0]).is_loopback for a in addresses)


def resolve_host(host: str | None) -> str:
    """The address to bind: 127.0.0.1 unless ``host`` (the explicit ``--host``) says otherwise.

    A non-loopback ``host`` is allowed (the user typed it) but printed as a WARNING on stderr:
    anyone who can reach the port can move the robot.
    """
    if host is None:
        return DEFAULT_HOST
    host = host.strip()
    if not host:
        raise PanelError("--host is empty; give an address (127.0.0.1 keeps the panel local)")
    if not is_loopback(host):
        _explicit_hosts.add(host)
        print(f"WARNING: the panel listens on {host}, not on loopback: whoever reaches this port with the "
              "panel's token (in its URL; none with --insecure) can move the robot (push it, change tasks, force transitions).", file=sys.stderr, flush=True)
    return host


def check_bind(host: str) -> None:
    """Refuse a non-loopback address that did not come through :func:`resolve_host`."""
    if not host or (not is_loopback(host) and host not in _explicit_hosts):
        raise PanelError(f"refusing to bind the panel to non-loopback address {host!r} without an explicit --host")
