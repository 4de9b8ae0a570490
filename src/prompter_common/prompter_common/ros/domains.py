"""ROS domains for the runners: a client participant that discovers on this machine only, as
the nodes do, and domain ids within the range ROS 2 allows, checked free before a graph starts
there (a second graph in one domain answers the first one's requests)."""
from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path
from typing import Dict, Iterable, List, Optional

import rclpy
from rclpy.context import Context
from rclpy.signals import SignalHandlerOptions

MAX_DOMAIN = 101        # the highest domain id ROS 2 calls safe on Linux (ports of 0..101)
PROBE = "prompter_domain_probe"
# Fast DDS finds a participant on this machine at once or, when its first announcements are
# missed, at its next one 3 s later (measured here: 32 of 60 within 0.2 s, the rest 2.5-3.1 s).
WAIT_S = 4.0
# Fast DDS forgets a participant that died without saying goodbye after its lease (20 s), so a
# domain a killed graph used is free again after that long.
LEASE_S = 25.0


class DomainBusy(RuntimeError):
    """A domain asked for by name holds nodes that are not ours."""


def init_client(domain_id: Optional[int] = None, context: Optional[Context] = None) -> Context:
    """rclpy initialised for a runner's client node: discovery on this machine unless the user's
    shell says otherwise (the graph's nodes get the same default from ``launch.Graph``), and
    Ctrl-C left to the runner, which stops its graph before it exits."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = context or Context()
    rclpy.init(context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    return context


def occupants(domains: Iterable[int], wait_s: float = WAIT_S) -> Dict[int, List[str]]:
    """The nodes found in each domain within ``wait_s`` (one probe participant per domain, all at
    once); a free domain maps to []. Hidden nodes (``_ros2cli_daemon``) and probes do not count."""
    probes = []
    try:
        for d in domains:
            ctx = init_client(d)
            probes.append((d, ctx, rclpy.create_node(PROBE, context=ctx, start_parameter_services=False,
                                                     enable_rosout=False)))
        deadline = time.monotonic() + wait_s
        while True:                     # until the wait is over or every domain shows a node
            found = {d: sorted({f"{ns.rstrip('/')}/{n}" for n, ns in node.get_node_names_and_namespaces()
                                if n != PROBE and not n.startswith("_")})
                     for d, _ctx, node in probes}
            if all(found.values()) or time.monotonic() > deadline:
                return found
            time.sleep(0.05)
    finally:
        for _d, ctx, node in probes:
            node.destroy_node()
            ctx.try_shutdown()


def require_free(domains: List[int], patience_s: Optional[float] = None, wait_s: float = WAIT_S) -> None:
    """Return once every domain asked for is free; a domain still busy after ``patience_s``
    (default LEASE_S: a killed graph's nodes leave within one lease) raises :class:`DomainBusy`
    naming its nodes."""
    deadline = time.monotonic() + (LEASE_S if patience_s is None else patience_s)
    while True:
        busy = {d: names for d, names in occupants(domains, wait_s).items() if names}
        if not busy or time.monotonic() > deadline:
            break
        time.sleep(1.0)
    if busy:
        raise DomainBusy("; ".join(f"ROS domain {d} is in use by {', '.join(names[:4])}"
                                   + (f" and {len(names) - 4} more" if len(names) > 4 else "")
                                   for d, names in sorted(busy.items())) + " (another graph or run?)")


def allocate(n: int, first: int, wait_s: float = WAIT_S) -> List[int]:
    """``n`` free domains, from ``first`` upwards to MAX_DOMAIN and then downwards from ``first``;
    candidates are probed ``n`` at a time. Raises :class:`DomainBusy` when fewer are free."""
    candidates = list(range(first, MAX_DOMAIN + 1)) + list(range(first - 1, -1, -1))
    free: List[int] = []
    while len(free) < n and candidates:
        batch, candidates = candidates[:n - len(free)], candidates[n - len(free):]
        free += [d for d, names in occupants(batch, wait_s).items() if not names]
    if len(free) < n:
        raise DomainBusy(f"only {len(free)} of 0..{MAX_DOMAIN} ROS domains are free; {n} needed")
    return sorted(free)


def claim(first: int, locks: Optional[Path] = None, wait_s: float = WAIT_S):
    """A free domain for one graph, held for this process's life: the first from ``first`` (as
    :func:`allocate` orders them) whose lock file on this host no other process holds and in
    which no node is found. Returns ``(domain, lock)``; closing ``lock`` (or exiting) frees it.
    Runners on one host (Ray actors of one or several runs) so never pick the same domain."""
    import fcntl
    locks = locks or Path(tempfile.gettempdir()) / "prompter-domains"
    locks.mkdir(parents=True, exist_ok=True)
    for d in list(range(first, MAX_DOMAIN + 1)) + list(range(first - 1, -1, -1)):
        lock = open(locks / f"{d}.lock", "w")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:                     # another runner on this host holds it
            lock.close()
            continue
        if not occupants([d], wait_s)[d]:
            return d, lock
        lock.close()                        # someone else's nodes: not ours to take
    raise DomainBusy(f"no free ROS domain in 0..{MAX_DOMAIN} on this host")
