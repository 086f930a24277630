"""fcctl: force control with compliant sensors for position-controlled robots."""

__version__ = "0.1.0"
