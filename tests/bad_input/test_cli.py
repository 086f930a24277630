"""Bad-input cases: command-line options that are unknown, missing, conflicting or out of range.

Click answers these before any command code runs (exit 2, usage and the problem on stderr); the
cases pin that no command starts work, and that fcctl's own checks (--quiet with --verbose,
--set syntax) say what is wrong in one line.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.bad_input.harness import Case, params, run_case


def _cli(id: str, argv: tuple[str, ...], message: str, exit_code: int = 2) -> Case:
    return Case(id=id, category="cli", argv=argv, exit_code=exit_code, message=message)


CASES = [
    _cli("cli-unknown-command", ("frobnicate",), r"No such command 'frobnicate'"),
    _cli("cli-unknown-option", ("simulate", "--bogus"), r"No such option: --bogus"),
    _cli("cli-bad-stage", ("simulate", "--stage", "9.9"), r"'9\.9' is not one of"),
    _cli("cli-stage-empty", ("simulate", "--stage", ""), r"is not one of"),
    _cli("cli-set-without-value", ("simulate", "--set"), r"'--set' requires an argument"),
    _cli("cli-set-without-equals", ("validate", "--set", "tool.mass"), r"expected PATH=VALUE"),
    _cli("cli-set-empty-path", ("validate", "--set", "=3"), r"expected PATH=VALUE"),
    _cli(
        "cli-set-not-a-number",
        ("validate", "--set", "tool.mass=abc"),
        r"--set tool\.mass=abc: tool\.mass: .*valid number",
    ),
    _cli("cli-set-unknown-key", ("validate", "--set", "nonexist.key=3"), r"nonexist: unknown key"),
    _cli("cli-quiet-and-verbose", ("simulate", "-q", "-v"), r"either --quiet or --verbose"),
    _cli("cli-validate-two-configs", ("validate", "a.yaml", "b.yaml"), r"unexpected extra"),
    _cli("cli-sweep-no-spec", ("sweep",), r"Missing argument"),
    _cli("cli-sweep-no-out", ("sweep", "drift_vs_lever_arm"), r"Missing option '--out'"),
    _cli(
        "cli-sweep-zero-workers",
        ("sweep", "drift_vs_lever_arm", "--out", "s", "--workers", "0"),
        r"'--workers'.*greater than or equal to 1",
    ),
    _cli(
        "cli-compare-negative-workers",
        ("compare", "packet_loss", "--out", "c", "--workers", "-1"),
        r"'--workers'.*greater than or equal to 1",
    ),
    _cli("cli-design-sensor-no-out", ("design-sensor", "large_scale_2x3"), r"Missing option"),
    _cli("cli-plot-no-run", ("plot",), r"Missing argument"),
    _cli("cli-plot-missing-run", ("plot", "nonexist"), r"nonexist: no such run directory"),
    _cli("cli-bench-zero-runs", ("bench", "--runs", "0"), r"'--runs'.*greater than or equal to 1"),
    _cli("cli-configs-bad-kind", ("configs", "--kind", "bogus"), r"no shipped config of kind"),
    _cli("cli-init-unknown-name", ("init", "nonexist_name"), r"no shipped config of that name"),
    _cli("cli-json-on-plot", ("plot", "nonexist", "--json"), r"No such option: --json"),
    _cli("cli-live-speed-zero", ("simulate", "--live", "--speed", "0"), r"0: --speed: .*> 0"),
    _cli("cli-live-speed-negative", ("simulate", "--live", "--speed", "-1"), r"--speed: .*> 0"),
    _cli("cli-live-speed-nan", ("simulate", "--live", "--speed", "nan"), r"nan: --speed: .*finite"),
    _cli("cli-live-speed-text", ("simulate", "--live", "--speed", "fast"), r"'--speed'"),
    _cli("cli-speed-without-live", ("simulate", "--speed", "2"), r"--speed: is for --live only"),
    _cli(
        "cli-live-address-no-port",
        ("simulate", "--live", "--live-address", "localhost"),
        r"localhost: --live-address: expected HOST:PORT",
    ),
    _cli(
        "cli-live-address-port-too-big",
        ("simulate", "--live", "--live-address", "127.0.0.1:70000"),
        r"--live-address: expected HOST:PORT",
    ),
    _cli("cli-robot-sim-unknown-protocol", ("robot-sim", "kuka"), r"'kuka' is not one of"),
    _cli("cli-robot-sim-no-send-to", ("robot-sim", "rsi"), r"--send-to: give where fcctl drive"),
    _cli(
        "cli-robot-sim-send-to-no-port",
        ("robot-sim", "rsi", "--send-to", "localhost"),
        r"localhost: --send-to: expected HOST:PORT",
    ),
    _cli(
        "cli-robot-sim-send-to-port-0",
        ("robot-sim", "egm", "--send-to", "127.0.0.1:0"),
        r"127\.0\.0\.1:0: --send-to: expected HOST:PORT.*1 \.\.\. 65535",
    ),
    _cli(
        "cli-robot-sim-rsi-cycle",
        ("robot-sim", "rsi", "--send-to", "127.0.0.1:9", "--cycle", "5"),
        r"5: --cycle: rsi runs at 4 or 12 ms",
    ),
    _cli(
        "cli-robot-sim-negative-max-missed",
        ("robot-sim", "rsi", "--send-to", "127.0.0.1:9", "--max-missed", "-1"),
        r"'--max-missed'.*greater than or equal to 0",
    ),
    _cli(
        "cli-robot-sim-bad-bind",
        ("robot-sim", "rsi", "--send-to", "127.0.0.1:9", "--bind", "127.0.0.1"),
        r"127\.0\.0\.1: --bind: expected HOST:PORT",
    ),
    _cli("cli-drive-no-robot", ("drive",), r"--robot: give rsi://HOST:PORT or egm://HOST:PORT"),
    _cli(
        "cli-drive-unknown-scheme",
        ("drive", "--robot", "kuka://127.0.0.1:49152"),
        r"kuka://127\.0\.0\.1:49152: --robot: .*rsi://HOST:PORT or egm://HOST:PORT",
    ),
    _cli(
        "cli-drive-no-port",
        ("drive", "--robot", "rsi://127.0.0.1"),
        r"--robot: .*rsi://HOST:PORT",
    ),
    _cli(
        "cli-drive-unknown-sensor",
        ("drive", "--robot", "rsi://127.0.0.1:49152", "--sensor", "ati://10.0.0.1"),
        r"--sensor: .*ati-netft://IP\[:PORT\], virtual or replay:RUN_DIR/STAGE",
    ),
    _cli(
        "cli-drive-unresolvable-host",
        ("drive", "--robot", "rsi://no-such-host.invalid:49152"),
        r"udp://no-such-host\.invalid:49152: cannot resolve the host",
    ),
    _cli(
        "cli-drive-bad-stage",
        ("drive", "--robot", "rsi://127.0.0.1:49152", "--stage", "4.9"),
        r"--stage 4\.9",
    ),
]

#: case id -> why it is not handled yet (a strict xfail).
KNOWN_GAPS: dict[str, str] = {}


@pytest.mark.parametrize("case", params(CASES, KNOWN_GAPS))
def test_case(case: Case, tmp_path: Path) -> None:
    run_case(case, tmp_path)
