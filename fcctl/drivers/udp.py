"""A UDP endpoint for the robots' and sensors' real-time interfaces: one socket, one peer.

KUKA RSI and ABB EGM send their packets to a host and port fcctl listens on, and expect the
answer from there; an ATI Net F/T sends its records to whoever asked for them. Either way
fcctl talks to one peer: the one configured, or the sender of the first valid packet. What
else arrives on the port — a packet from another sender, one longer than the protocol
allows (perhaps cut by the buffer), one the protocol's codec cannot read — is dropped and
counted by reason, never raised: a robot cell's network carries more than fcctl's packets,
and one bad packet must not stop a running robot.
"""

from __future__ import annotations

import errno
import selectors
import socket
import struct
import sys
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

from fcctl.addresses import join_address
from fcctl.errors import ConfigError, FcctlError

T = TypeVar("T")

#: Reasons a packet is dropped (keys of `UdpEndpoint.dropped`, besides the codecs' own).
OVERSIZED = "oversized"
FOREIGN = "foreign sender"
SOCKET_ERROR = "socket error"

#: Datagrams read after the deadline, so that a receive with timeout 0 drains the queue
#: but a sender flooding the port with refused packets cannot hold it.
_LATE_READS = 256


class PacketError(FcctlError):
    """A packet that is not what the protocol says: broken XML or protobuf, a missing
    element, a bad number, a short record.

    Attributes:
        reason: a short key the endpoint counts the packet under ("broken xml", ...).
    """

    def __init__(self, message: str, reason: str = "malformed") -> None:
        self.reason = reason
        super().__init__(message)


Address = tuple[str, int]


@dataclass(frozen=True)
class Received(Generic[T]):
    """One valid packet: what the codec made of it, who sent it and when it arrived.

    Attributes:
        value: the decoded packet.
        sender: (host, port) it came from.
        arrival_ns: when it arrived, on `time.monotonic_ns()`'s clock: the kernel's receive
            stamp (Linux, SO_TIMESTAMPNS), so that the time it waited in the socket's queue
            counts; elsewhere the instant the socket handed it over.
    """

    value: T
    sender: Address
    arrival_ns: int


def url_address(host: str, port: int) -> str:
    """`udp://host:port`, with an IPv6 host in brackets: how messages name an address."""
    return f"udp://{join_address(host, port)}"


def resolve(host: str, port: int) -> tuple[socket.AddressFamily, Address]:
    """The first UDP address `host` resolves to, and its family; a host that does not
    resolve is bad input (ConfigError naming it)."""
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)
    except (socket.gaierror, UnicodeError) as exc:
        raise ConfigError.single(
            url_address(host, port), f"cannot resolve the host ({exc}); give an IP address"
        ) from None
    family, _, _, _, sockaddr = infos[0]
    return family, (str(sockaddr[0]), int(sockaddr[1]))


#: Linux's SO_TIMESTAMPNS (and its control message SCM_TIMESTAMPNS): the kernel stamps each
#: datagram with its receive time, a struct timespec in CLOCK_REALTIME (Python's socket
#: module does not name the option).
_SO_TIMESTAMPNS = 35
_TIMESPEC = struct.Struct("@qq")
_STAMP_SPACE = socket.CMSG_SPACE(_TIMESPEC.size)


def _ask_kernel_stamps(sock: socket.socket) -> bool:
    """Ask the kernel to stamp each datagram's arrival; whether it will (Linux)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        sock.setsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS, 1)
    except OSError:
        return False
    return True


def _kernel_arrival_ns(ancillary: list[tuple[int, int, bytes]]) -> int:
    """The datagram's arrival on the monotonic clock [ns]: the kernel's receive stamp, moved
    from the realtime clock by the two clocks' difference now, or else this instant (the
    time it was read, which misses how long it waited in the socket's queue)."""
    now_ns = time.monotonic_ns()
    for level, kind, data in ancillary:
        if level == socket.SOL_SOCKET and kind == _SO_TIMESTAMPNS and len(data) >= 16:
            seconds, nanoseconds = _TIMESPEC.unpack_from(data)
            stamp = seconds * 1_000_000_000 + nanoseconds - (time.time_ns() - now_ns)
            return min(stamp, now_ns)  # a clock step (NTP) never puts an arrival in the future
    return now_ns


class UdpEndpoint:
    """A bound UDP socket that receives a protocol's packets from one peer and answers it.

    Args:
        host, port: where to listen (port 0: any free port; see `address`). An IPv6 host
            binds an IPv6-only socket (`::` takes no IPv4 packets; bind `0.0.0.0` for those).
        max_packet_bytes: the protocol's longest packet; a longer datagram is dropped and
            counted as `oversized` (the receive buffer is one byte longer and the kernel's
            truncation flag is read, so a cut packet is never taken for a whole one).
        peer: the only (host, port) packets are accepted from and answers go to; None: the
            sender of the first valid packet.

    Raises:
        ConfigError: the host does not resolve, or the address cannot be bound (a port in
            use names the address and what to do).
    """

    def __init__(
        self, host: str, port: int, *, max_packet_bytes: int, peer: Address | None = None
    ) -> None:
        family, address = resolve(host, port)
        self.max_packet_bytes = max_packet_bytes
        self.peer: Address | None = None
        if peer is not None:
            peer_family, self.peer = resolve(*peer)
            if peer_family != family:
                raise ConfigError.single(
                    url_address(*peer),
                    f"the peer is not reachable from {url_address(host, port)} (one is IPv4, "
                    "the other IPv6); give both in the same family",
                )
        self.dropped: Counter[str] = Counter()
        self.received = 0
        self._buffer = bytearray(max_packet_bytes + 1)
        self._view = memoryview(self._buffer)
        sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            if family == socket.AF_INET6:
                sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            sock.bind(address)
        except OSError as exc:
            sock.close()
            what = (
                "is in use: another driver or fcctl drive listens there; stop it or choose "
                "another port"
                if exc.errno == errno.EADDRINUSE
                else f"cannot be bound ({exc.strerror}): give an address of this machine"
            )
            raise ConfigError.single(url_address(*address), f"the address {what}") from None
        sock.setblocking(False)
        self._kernel_stamps = _ask_kernel_stamps(sock)
        self._socket = sock
        self._selector = selectors.DefaultSelector()
        self._selector.register(sock, selectors.EVENT_READ)

    @property
    def address(self) -> Address:
        """The (host, port) the socket is bound to (the free port chosen for port 0)."""
        name = self._socket.getsockname()
        return str(name[0]), int(name[1])

    def receive(self, decode: Callable[[bytes], T], timeout: float) -> Received[T] | None:
        """The next valid packet from the peer, decoded, or None after `timeout` seconds
        (0: only what is queued already).

        Packets from another sender, oversized ones and those `decode` refuses with a
        PacketError are dropped and counted in `dropped` (by the PacketError's reason); the
        first valid packet's sender becomes the peer when none was configured.
        """
        deadline = time.monotonic() + timeout
        late_reads = _LATE_READS  # past the deadline, a flood of refused packets ends too
        while True:
            got = self._read_one()
            if isinstance(got, tuple):
                data, sender, arrival_ns = got
                if self.peer is not None and sender != self.peer:
                    self.dropped[FOREIGN] += 1
                else:
                    try:
                        value = decode(data)
                    except PacketError as exc:
                        self.dropped[exc.reason] += 1
                    else:
                        if self.peer is None:
                            self.peer = sender
                        self.received += 1
                        return Received(value, sender, arrival_ns)
            remaining = deadline - time.monotonic()
            if got is False and (remaining <= 0.0 or not self._selector.select(remaining)):
                return None
            if remaining <= 0.0:
                late_reads -= 1
                if late_reads == 0:
                    return None

    def _read_one(self) -> tuple[bytes, Address, int] | bool:
        """One datagram; False if none is queued, True if one was read and dropped
        (oversized, or an error the socket reported)."""
        try:
            size, ancillary, flags, sender = self._socket.recvmsg_into(
                [self._view], _STAMP_SPACE if self._kernel_stamps else 0
            )
        except (BlockingIOError, InterruptedError):
            return False
        except OSError:
            # An ICMP error of an earlier answer (port unreachable, ...) queued on the socket.
            self.dropped[SOCKET_ERROR] += 1
            return True
        arrival_ns = _kernel_arrival_ns(ancillary)
        if size > self.max_packet_bytes or flags & socket.MSG_TRUNC:
            self.dropped[OVERSIZED] += 1
            return True
        return bytes(self._view[:size]), (str(sender[0]), int(sender[1])), arrival_ns

    def send(self, data: bytes, to: Address | None = None) -> bool:
        """Send `data` to `to` (default: the peer); False if there is no peer yet or the
        network refused it (counted as a socket error)."""
        target = to if to is not None else self.peer
        if target is None:
            return False
        try:
            self._socket.sendto(data, target)
        except OSError:
            self.dropped[SOCKET_ERROR] += 1
            return False
        return True

    def close(self) -> None:
        """Close the socket (idempotent)."""
        if self._socket.fileno() >= 0:
            self._selector.close()
            self._socket.close()

    def __enter__(self) -> UdpEndpoint:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
