"""HOST:PORT on the command line: where fcctl listens or sends (`--live-address`,
`fcctl robot-sim --send-to`, ...)."""

from __future__ import annotations

from fcctl.errors import ConfigError


def parse_address(text: str, option: str, *, any_port: bool = True) -> tuple[str, int]:
    """(host, port) of HOST:PORT, an IPv6 host in brackets ([::1]:8765).

    Args:
        option: the command-line option it came from, for the message.
        any_port: whether port 0 (any free one) is allowed.

    Raises:
        ConfigError: not HOST:PORT with a port in range (located at `option`).
    """
    host, colon, port = text.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    lowest = 0 if any_port else 1
    if not colon or not host or not port.isdigit() or not lowest <= int(port) <= 65535:
        ports = "0 ... 65535; 0: any free one" if any_port else "1 ... 65535"
        raise ConfigError.single(
            text, f"expected HOST:PORT, e.g. 127.0.0.1:8765 (a port in {ports})", path=option
        )
    return host, int(port)


def join_address(host: str, port: int) -> str:
    """HOST:PORT, an IPv6 host in brackets ([::1]:8765): the reverse of `parse_address`, as
    messages and URLs name an address."""
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
