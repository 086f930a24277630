"""Short human-readable lines about a run, for the terminal."""

from __future__ import annotations

from typing import Any


def _fmt(value: Any, spec: str, unit: str) -> str:
    return "n/a" if value is None else f"{value:{spec}} {unit}"


def stage_lines(stage: str, m: dict[str, Any]) -> list[str]:
    """A few lines per stage: status, contact (and its loss), force held, drifts, saturation,
    and one line per flag (what a completed stage did not achieve)."""
    lines = [f"stage {stage}: {m['status']}" + (f" ({m['message']})" if m.get("message") else "")]
    if m.get("contact_time_s") is None:
        lines.append("  no contact")
    elif m.get("contact_lost_s") is not None:
        lines.append(
            f"  contact at {m['contact_time_s']:.2f} s, lost at {m['contact_lost_s']:.2f} s "
            f"(off the object for {m['contact_lost_duration_s']:.2f} s)"
        )
    else:
        lines.append(f"  contact at {m['contact_time_s']:.2f} s")
    if m.get("desired_normal_force_N") and m.get("normal_force_final_mean_N") is not None:
        error, std = m.get("normal_force_final_error"), m.get("normal_force_final_std_N")
        lines.append(
            "  normal force, last 2 s: "
            f"{m['normal_force_final_mean_N']:.1f} ± {_fmt(std, '.1f', 'N')} "
            f"(desired {m['desired_normal_force_N']:.1f} N, "
            f"error {_fmt(None if error is None else 100 * error, '+.1f', '%')})"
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
    lines.extend(f"  flagged: {text}" for text in (m.get("flags") or {}).values())
    return lines
