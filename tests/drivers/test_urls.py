"""`fcctl drive --robot URL --sensor URL`: the forms that are taken and the ones refused."""

from __future__ import annotations

from pathlib import Path

import pytest

from fcctl.addresses import join_address, parse_address
from fcctl.drivers.urls import RobotUrl, SensorUrl, parse_robot_url, parse_sensor_url
from fcctl.errors import ConfigError


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("rsi://0.0.0.0:49152", RobotUrl("rsi", "0.0.0.0", 49152)),
        ("egm://127.0.0.1:6510", RobotUrl("egm", "127.0.0.1", 6510)),
        ("RSI://[::1]:6008", RobotUrl("rsi", "::1", 6008)),
        ("egm://robot-cell.local:6510", RobotUrl("egm", "robot-cell.local", 6510)),
    ],
)
def test_robot_urls_name_the_protocol_and_where_fcctl_listens(
    text: str, expected: RobotUrl
) -> None:
    assert parse_robot_url(text) == expected


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("kuka://10.0.0.2:49152", r"kuka://10\.0\.0\.2:49152: --robot: unknown scheme 'kuka'"),
        ("10.0.0.2:49152", r"--robot: no scheme: give rsi://HOST:PORT or egm://HOST:PORT"),
        ("rsi://10.0.0.2", r"--robot: no port"),
        ("rsi://10.0.0.2:0", r"--robot: port 0 is not in 1 \.\.\. 65535"),
        ("rsi://10.0.0.2:70000", r"--robot: Port out of range"),
        ("rsi://10.0.0.2:port", r"--robot: Port could not be cast"),
        ("rsi://:49152", r"--robot: expected rsi://HOST:PORT"),
        ("egm://10.0.0.2:6510/path", r"--robot: expected"),
    ],
)
def test_a_robot_url_of_another_form_is_refused_saying_which_forms_are_taken(
    text: str, message: str
) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_robot_url(text)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("ati-netft://192.168.1.1", SensorUrl("ati-netft", "192.168.1.1", 49152)),
        ("ati-netft://192.168.1.1:50000", SensorUrl("ati-netft", "192.168.1.1", 50000)),
        ("virtual", SensorUrl("virtual")),
        ("replay:runs/paper/4.3", SensorUrl("replay", stage_log=Path("runs/paper/4.3"))),
    ],
)
def test_sensor_urls(text: str, expected: SensorUrl) -> None:
    assert parse_sensor_url(text) == expected


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("netft://192.168.1.1", r"--sensor: not a sensor fcctl knows: give ati-netft://IP"),
        ("Virtual!", r"not a sensor fcctl knows"),
        ("replay:", r"--sensor: give the recorded stage: replay:RUN_DIR/STAGE"),
        ("ati-netft://192.168.1.1:0", r"port 0 is not in 1 \.\.\. 65535"),
        ("ati-netft://", r"--sensor: expected ati-netft://IP\[:PORT\]"),
    ],
)
def test_a_sensor_of_another_form_is_refused(text: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_sensor_url(text)


@pytest.mark.parametrize(
    "text",
    ["rsi://0.0.0.0:49152", "egm://[::1]:6510", "ati-netft://192.168.1.1:49152",
     "ati-netft://[fe80::1]:49152", "virtual", "replay:runs/x/4.3"],
)  # fmt: skip
def test_a_url_says_itself_as_the_user_gave_it(text: str) -> None:
    parsed = parse_robot_url(text) if "://" in text and "netft" not in text else None
    url = parsed if parsed is not None else parse_sensor_url(text)
    assert url.text == text


@pytest.mark.parametrize(("host", "port"), [("127.0.0.1", 8765), ("::1", 0), ("cell.local", 1)])
def test_join_address_is_the_reverse_of_parse_address(host: str, port: int) -> None:
    joined = join_address(host, port)
    assert parse_address(joined, "--x") == (host, port)
    assert ("[" in joined) == (":" in host)
