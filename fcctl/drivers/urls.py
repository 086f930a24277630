"""The robot and sensor of `fcctl drive`, as the command line names them (issue 10, req 1).

- `--robot rsi://HOST:PORT` or `egm://HOST:PORT`: the protocol, and where fcctl listens for
  the robot's packets (the robot controller is configured to send there);
- `--sensor ati-netft://IP[:PORT]` (an ATI Net F/T; its RDT port 49152 by default),
  `virtual` (the config's sensor, tool and contact moved by the robot's measured joints) or
  `replay:RUN_DIR/STAGE` (the readings of a recorded stage).

A name that is none of these is refused with the forms it may take (a ConfigError, exit 2),
before anything is bound or started. Whether a host resolves and a port is free is found when
the endpoint is bound (`fcctl.drivers.udp.UdpEndpoint`), also before the robot moves.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal
from urllib.parse import urlsplit

from fcctl.addresses import join_address
from fcctl.drivers.netft import RDT_PORT
from fcctl.errors import ConfigError

ROBOT_FORMS = "rsi://HOST:PORT or egm://HOST:PORT (where fcctl listens for the robot)"
SENSOR_FORMS = "ati-netft://IP[:PORT], virtual or replay:RUN_DIR/STAGE"


@dataclass(frozen=True)
class RobotUrl:
    """`--robot`: the protocol and the address fcctl listens on."""

    protocol: Literal["rsi", "egm"]
    host: str
    port: int

    @property
    def text(self) -> str:
        """The URL, as the user gives it (an IPv6 host in brackets)."""
        return f"{self.protocol}://{join_address(self.host, self.port)}"


@dataclass(frozen=True)
class SensorUrl:
    """`--sensor`: a Net F/T at (host, port), the virtual sensor, or a recorded stage."""

    kind: Literal["ati-netft", "virtual", "replay"]
    host: str | None = None
    port: int | None = None
    stage_log: Path | None = None

    @property
    def text(self) -> str:
        """The URL, as the user gives it."""
        if self.kind == "ati-netft":
            assert self.host is not None and self.port is not None
            return f"ati-netft://{join_address(self.host, self.port)}"
        return "virtual" if self.kind == "virtual" else f"replay:{self.stage_log}"


def _host_port(text: str, option: str, forms: str, default_port: int | None) -> tuple[str, int]:
    try:
        parts = urlsplit(text)
        host, port = parts.hostname, parts.port
    except ValueError as exc:  # a port out of range or not a number
        raise ConfigError.single(text, f"{exc}: give {forms}", path=option) from None
    if not host or parts.path not in ("", "/") or parts.query or parts.fragment:
        raise ConfigError.single(text, f"expected {forms}", path=option)
    if port is None:
        if default_port is None:
            raise ConfigError.single(text, f"no port: give {forms}", path=option)
        port = default_port
    if not 1 <= port <= 65535:
        raise ConfigError.single(text, f"port {port} is not in 1 ... 65535", path=option)
    return host, port


def parse_robot_url(text: str, option: str = "--robot") -> RobotUrl:
    """`rsi://HOST:PORT` or `egm://HOST:PORT`.

    Raises:
        ConfigError: another scheme, no host or port, a port out of range (at `option`).
    """
    scheme = text.partition("://")[0].lower() if "://" in text else ""
    if scheme not in ("rsi", "egm"):
        what = f"unknown scheme {scheme!r}" if scheme else "no scheme"
        raise ConfigError.single(text, f"{what}: give {ROBOT_FORMS}", path=option)
    host, port = _host_port(text, option, ROBOT_FORMS, None)
    return RobotUrl("rsi" if scheme == "rsi" else "egm", host, port)


def parse_sensor_url(text: str, option: str = "--sensor") -> SensorUrl:
    """`ati-netft://IP[:PORT]`, `virtual` or `replay:RUN_DIR/STAGE`.

    Raises:
        ConfigError: none of these forms (at `option`).
    """
    if text == "virtual":
        return SensorUrl("virtual")
    if text.startswith("replay:"):
        path = text.removeprefix("replay:")
        if not path:
            raise ConfigError.single(
                text, "give the recorded stage: replay:RUN_DIR/STAGE", path=option
            )
        return SensorUrl("replay", stage_log=Path(path))
    if text.lower().startswith("ati-netft://"):
        host, port = _host_port(text, option, SENSOR_FORMS, RDT_PORT)
        return SensorUrl("ati-netft", host, port)
    raise ConfigError.single(text, f"not a sensor fcctl knows: give {SENSOR_FORMS}", path=option)
