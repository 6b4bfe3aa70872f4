"""A Dask scheduler address checked before a run starts: ``tcp://host:port`` (or ``host:port``,
``tls://``, ``ws://``, ``wss://``), a host without spaces and a port from 1 to 65535. A
garbage address is exit 2 naming ``--scheduler``, the value and the valid forms, instead of a
``ValueError`` from deep inside distributed (an internal error) or a 20 s wait for port 99999."""

from __future__ import annotations

from fittsbench.core.errors import ScenarioError, shorten

#: The schemes a scheduler listens on (distributed's ``inproc`` lives in one process only).
SCHEMES = ("tcp", "tls", "ws", "wss")
VALID = "valid: tcp://HOST:PORT (or HOST:PORT, tls://, ws://, wss://) with a port from 1 to 65535"


def check_scheduler_address(address: str) -> str:
    """``address`` when a Dask client could connect to it.

    Raises:
        ScenarioError: naming ``--scheduler``, the address, what is wrong and what is valid.
    """
    shown = shorten(repr(address))
    scheme, sep, rest = address.strip().rpartition("://")
    if not sep:
        scheme, rest = "tcp", address.strip()
    if scheme not in SCHEMES:
        raise ScenarioError(f"--scheduler: {shown} has the scheme {scheme!r}; {VALID}")
    host, colon, port_text = rest.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    if not colon or not host or any(c.isspace() or c in "/?#@" for c in host):
        raise ScenarioError(f"--scheduler: {shown} is not HOST:PORT; {VALID}")
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise ScenarioError(f"--scheduler: {shown} has the port {port_text!r}; {VALID}")
    if ":" in host and not rest.startswith("["):
        raise ScenarioError(
            f"--scheduler: {shown}: an IPv6 host needs brackets ([::1]:8786); {VALID}"
        )
    return address.strip()
