"""Short human-readable lines about a run, for the terminal."""

from __future__ import annotations

from typing import Any


def _fmt(value: Any, spec: str, unit: str) -> str:
    return "n/a" if value is None else f"{value:{spec}} {unit}"


def stage_lines(stage: str, m: dict[str, Any]) -> list[str]:
    """A few lines per stage: status, contact, force held, drifts, saturation."""
    lines = [f"stage {stage}: {m['status']}" + (f" ({m['message']})" if m.get("message") else "")]
    if m.get("contact_time_s") is None:
        lines.append("  no contact")
    else:
        lines.append(f"  contact at {m['contact_time_s']:.2f} s")
    if m.get("desired_normal_force_N"):
        lines.append(
            "  normal force, last 2 s: "
            f"{m['normal_force_final_mean_N']:.1f} ± {m['normal_force_final_std_N']:.1f} N "
            f"(desired {m['desired_normal_force_N']:.1f} N, "
            f"error {100 * m['normal_force_final_error']:+.1f} %)"
        )
    if "desired_beta_drift_mrad" in m:
        lines.append(
            "  drift of the desired pose during the hold: "
            f"β {_fmt(m['desired_beta_drift_mrad'], '+.2f', 'mrad')}, "
            f"x {_fmt(m['desired_x_drift_mm'], '+.3f', 'mm')}"
        )
    if m.get("saturated_readings"):
        lines.append(
            f"  sensor saturated in {m['saturated_readings']} readings "
            f"(first at {m['first_saturation_s']:.3f} s)"
        )
    return lines
