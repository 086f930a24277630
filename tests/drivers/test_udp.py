"""The UDP endpoint: one peer, everything else dropped and counted, clear errors at bind.

Real sockets on the loopback interfaces (IPv4 and IPv6); every receive has a timeout and
returns by itself; nothing here measures time.
"""

from __future__ import annotations

import socket
import sys
import time

import pytest

from fcctl.drivers import udp
from fcctl.drivers.udp import FOREIGN, OVERSIZED, PacketError, UdpEndpoint
from fcctl.errors import ConfigError

HOSTS = ["127.0.0.1", "::1"]
WAIT = 5.0  # [s] a receive that expects a packet; it returns as soon as one is there


def accept_ok(data: bytes) -> bytes:
    """A codec for the tests: b'ok…' is a packet, anything else is malformed."""
    if not data.startswith(b"ok"):
        raise PacketError(f"{data[:8]!r} is not ok", "not ok")
    return data


@pytest.mark.parametrize("host", HOSTS)
def test_the_first_valid_sender_becomes_the_peer_and_others_are_dropped(host: str) -> None:
    with (
        UdpEndpoint(host, 0, max_packet_bytes=64) as endpoint,
        UdpEndpoint(host, 0, max_packet_bytes=64) as robot,
        UdpEndpoint(host, 0, max_packet_bytes=64) as stranger,
    ):
        robot.send(b"garbage", endpoint.address)  # malformed: does not make robot the peer
        robot.send(b"ok 1", endpoint.address)
        got = endpoint.receive(accept_ok, WAIT)
        assert got is not None and got.value == b"ok 1" and got.sender == robot.address
        assert endpoint.peer == robot.address

        stranger.send(b"ok from elsewhere", endpoint.address)
        robot.send(b"ok 2", endpoint.address)
        got = endpoint.receive(accept_ok, WAIT)
        assert got is not None and got.value == b"ok 2"
        assert endpoint.dropped == {"not ok": 1, FOREIGN: 1}
        assert endpoint.received == 2

        assert endpoint.send(b"answer")  # to the peer
        answer = robot.receive(lambda d: d, WAIT)
        assert answer is not None and answer.value == b"answer"


def test_a_configured_peer_is_the_only_sender_accepted() -> None:
    with (
        UdpEndpoint("127.0.0.1", 0, max_packet_bytes=64) as robot,
        UdpEndpoint("127.0.0.1", 0, max_packet_bytes=64, peer=robot.address) as endpoint,
        UdpEndpoint("127.0.0.1", 0, max_packet_bytes=64) as stranger,
    ):
        stranger.send(b"ok", endpoint.address)
        robot.send(b"ok robot", endpoint.address)
        got = endpoint.receive(accept_ok, WAIT)
        assert got is not None and got.value == b"ok robot"
        assert endpoint.dropped == {FOREIGN: 1}


@pytest.mark.parametrize("host", HOSTS)
def test_packets_longer_than_the_protocol_allows_are_dropped_not_cut(host: str) -> None:
    with (
        UdpEndpoint(host, 0, max_packet_bytes=100) as endpoint,
        UdpEndpoint(host, 0, max_packet_bytes=100) as robot,
    ):
        robot.send(b"ok" + b"x" * 99, endpoint.address)  # 101 bytes
        robot.send(b"ok" + b"x" * 4000, endpoint.address)  # far beyond the buffer
        robot.send(b"ok" + b"x" * 98, endpoint.address)  # exactly 100
        got = endpoint.receive(accept_ok, WAIT)
        assert got is not None and len(got.value) == 100
        assert endpoint.dropped == {OVERSIZED: 2}


def test_a_receive_without_packets_returns_none() -> None:
    with UdpEndpoint("127.0.0.1", 0, max_packet_bytes=64) as endpoint:
        assert endpoint.receive(accept_ok, 0.0) is None
        assert endpoint.receive(accept_ok, 0.02) is None
        assert not endpoint.send(b"to nobody")  # no peer yet
        assert endpoint.dropped == {}


def test_a_flood_of_refused_packets_cannot_hold_a_poll(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(udp, "_LATE_READS", 10)  # 10 reads past the deadline, then return
    with (
        UdpEndpoint("127.0.0.1", 0, max_packet_bytes=64) as endpoint,
        UdpEndpoint("127.0.0.1", 0, max_packet_bytes=64) as robot,
    ):
        for _ in range(50):  # well inside the kernel's receive buffer
            robot.send(b"bad", endpoint.address)
        robot.send(b"ok", endpoint.address)
        assert endpoint.receive(accept_ok, 0.0) is None
        assert endpoint.dropped["not ok"] <= 11
        got = None
        for _ in range(10):  # a few more polls reach the valid packet behind the flood
            got = endpoint.receive(accept_ok, 0.0)
            if got is not None:
                break
        assert got is not None and got.value == b"ok"
        assert endpoint.dropped["not ok"] == 50


def test_a_codec_error_other_than_packet_error_is_a_bug_and_raised() -> None:
    def broken(data: bytes) -> bytes:
        raise ZeroDivisionError

    with (
        UdpEndpoint("127.0.0.1", 0, max_packet_bytes=64) as endpoint,
        UdpEndpoint("127.0.0.1", 0, max_packet_bytes=64) as robot,
    ):
        robot.send(b"ok", endpoint.address)
        with pytest.raises(ZeroDivisionError):
            endpoint.receive(broken, WAIT)


@pytest.mark.parametrize("host", HOSTS)
def test_a_port_in_use_is_a_clear_error_naming_the_address(host: str) -> None:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_DGRAM) as taken:
        taken.bind((host, 0))
        port = taken.getsockname()[1]
        with pytest.raises(ConfigError, match="is in use") as error:
            UdpEndpoint(host, port, max_packet_bytes=64)
    shown = f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
    assert f"udp://{shown}" in str(error.value)


def test_an_unresolvable_host_is_a_clear_error() -> None:
    with pytest.raises(ConfigError, match="cannot resolve the host"):
        UdpEndpoint("no-such-host.invalid", 0, max_packet_bytes=64)


def test_a_peer_of_the_other_family_is_refused() -> None:
    with pytest.raises(ConfigError, match="IPv4, the other IPv6"):
        UdpEndpoint("127.0.0.1", 0, max_packet_bytes=64, peer=("::1", 49152))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="kernel stamps: Linux")
@pytest.mark.parametrize("host", HOSTS)
def test_the_arrival_is_when_the_kernel_received_the_packet_not_when_it_was_read(
    host: str,
) -> None:
    """A packet that waits in the socket's queue (the reader busy elsewhere) keeps the time
    it arrived: the kernel's stamp, on the monotonic clock. Its latency to an answer then
    counts the wait. The 50 ms are a lower bound of the wait, whatever the machine's load."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with (
        UdpEndpoint(host, 0, max_packet_bytes=64) as endpoint,
        socket.socket(family, socket.SOCK_DGRAM) as sender,
    ):
        sent_ns = time.monotonic_ns()
        sender.sendto(b"ok", endpoint.address)
        time.sleep(0.05)  # the packet waits in the queue
        got = endpoint.receive(accept_ok, WAIT)
        read_ns = time.monotonic_ns()
    assert got is not None
    assert sent_ns - 2_000_000 <= got.arrival_ns <= read_ns - 45_000_000
