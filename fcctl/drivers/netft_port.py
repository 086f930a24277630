"""The sensor port of an ATI Net F/T over UDP (`fcctl drive --sensor ati-netft://IP[:PORT]`,
issue 10 requirement 7).

The sensor streams RDT records after a start-streaming request (fcctl.drivers.netft: the
requests, the records, the calibration). `NetFtSensor` asks for them, keeps the newest that
arrived, and gives it to the controller as its reading: the load turned into the compliant
sensor's deflection with the experiment's sensor compliance, stamped with the time it
arrived (a sensor watchdog compares that time with the clock). It stops the stream when
closed. A sensor that sends nothing after the request is refused at start with what to check.
"""

from __future__ import annotations

import time

from fcctl.config.drive import NetFtConfig
from fcctl.config.sensor import SensorConfig
from fcctl.drivers.netft import NetFtCodec, RdtRecord, parse_rdt
from fcctl.drivers.udp import Address, UdpEndpoint, url_address
from fcctl.errors import FcctlError
from fcctl.ports import SensorReading

#: The longest RDT packet read: a buffered packet of up to 40 records of 36 bytes.
MAX_PACKET = 40 * 36


class SensorSilent(FcctlError):
    """The sensor sent no record after the start-streaming request."""


class NetFtSensor:
    """The newest reading of an ATI Net F/T, as the controller's sensor port.

    Args:
        sensor: (IP, port) of the sensor (port: its RDT port, 49152 by default).
        netft: the calibration and streaming settings (`drive.netft`).
        sensor_config: the experiment's sensor section (its compliance and pre-stress turn
            the measured load into the deflection, its range marks saturation).
        bind: where to listen (port 0: any free one).

    Raises:
        ConfigError: the calibration is not set, the host does not resolve, or the local
            address cannot be bound.
    """

    def __init__(
        self,
        sensor: Address,
        netft: NetFtConfig,
        sensor_config: SensorConfig,
        *,
        bind: Address = ("0.0.0.0", 0),
    ) -> None:
        self.codec = NetFtCodec(netft, sensor_config)
        self.sensor = sensor
        self.endpoint = UdpEndpoint(*bind, max_packet_bytes=MAX_PACKET, peer=sensor)
        self.newest: SensorReading | None = None
        self.records = 0
        self._last_sequence: int | None = None
        self.lost = 0  # records the sequence numbers say did not arrive
        self.stale = 0  # records older than one already taken (reordered), skipped

    def start(self, timeout: float = 1.0) -> SensorReading:
        """Ask for the stream and wait for its first record, at most `timeout` seconds.

        Raises:
            SensorSilent: nothing came: the sensor is off, at another address, or streams
                elsewhere (the message says what to check).
        """
        deadline = time.monotonic() + timeout
        while (remaining := deadline - time.monotonic()) > 0.0:
            self.endpoint.send(self.codec.start_request())
            if self._take(min(remaining, 0.1)):
                assert self.newest is not None
                return self.newest
        raise SensorSilent(
            f"{url_address(*self.sensor)}: no RDT record within {timeout:g} s of asking: is "
            "the Net F/T on, at this IP and port, and is RDT enabled on its settings page?"
        )

    def request(self) -> None:
        """Ask for the stream (again), without waiting: for a caller that polls (`poll`)."""
        self.endpoint.send(self.codec.start_request())

    def poll(self) -> SensorReading | None:
        """The newest reading that arrived (every record queued is taken first), None
        before the first one; never waits."""
        self._take(0.0)
        return self.newest

    def read(self) -> SensorReading:
        """The newest reading that arrived (every record queued is taken first)."""
        self._take(0.0)
        if self.newest is None:
            raise SensorSilent(f"{url_address(*self.sensor)}: read before start()")
        return self.newest

    def _take(self, timeout: float) -> bool:
        """Take the queued records (waiting up to `timeout` for the first); whether any new
        one came. A record older than the newest (reordered by the network) is skipped."""
        got = self.endpoint.receive(parse_rdt, timeout)
        taken = False
        while got is not None:
            for record in got.value:
                if self._is_new(record):
                    self.newest = self.codec.reading(record, got.arrival_ns * 1e-9)
                    taken = True
            got = self.endpoint.receive(parse_rdt, 0.0)
        return taken

    def _is_new(self, record: RdtRecord) -> bool:
        """Count the record; whether it is newer than the last taken (sequence numbers wrap
        at 2³²), counting the ones skipped in between as lost."""
        self.records += 1
        if self._last_sequence is not None:
            ahead = (record.rdt_sequence - self._last_sequence) % 2**32
            if ahead == 0 or ahead >= 2**31:
                self.stale += 1
                return False
            self.lost += ahead - 1
        self._last_sequence = record.rdt_sequence
        return True

    def close(self) -> None:
        """Stop the stream (one request; the sensor stops on it) and close the socket."""
        self.endpoint.send(self.codec.stop_request())
        self.endpoint.close()
