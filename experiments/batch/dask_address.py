"""The form of a Dask scheduler address, checked before anything is imported or run (a light
module: the command line refuses ``--scheduler nonsense`` without loading Dask or the
simulator)."""

from __future__ import annotations

import re

from fenceless.experiments.errors import ScenarioError

DASK_PROTOCOLS = ("tcp", "tls", "ws", "wss", "ucx")
"""The Dask comm protocols a scheduler can be reached with from another process."""
_ADDRESS = re.compile(
    r"(?:(?P<protocol>[a-z]+)://)?(?P<host>[^\s:/]+|\[[0-9a-fA-F:]+\]):(?P<port>\d+)"
)


def check_scheduler_address(address: str) -> str:
    """``address`` if it has the form of a Dask scheduler address, ``[protocol://]host:port``.

    Raises:
        ScenarioError: naming the address and the form expected.
    """
    m = _ADDRESS.fullmatch(address.strip()) if isinstance(address, str) else None
    protocol = m.group("protocol") if m else None
    if (
        m is None
        or not 0 < int(m.group("port")) < 65536
        or (protocol is not None and protocol not in DASK_PROTOCOLS)
    ):
        raise ScenarioError(
            f"--scheduler {address!r}: not a Dask scheduler address; expected "
            f"[protocol://]host:port with a protocol of {list(DASK_PROTOCOLS)} and a port in "
            "1..65535, e.g. tcp://127.0.0.1:8786"
        )
    return address.strip()
