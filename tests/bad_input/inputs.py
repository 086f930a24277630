"""Texts the loading cases start from: minimal specs of each kind and hostile YAML.

`BASE` extends the shipped point-surface experiment, so that a case adds only what it tries.
"""

from __future__ import annotations

#: An experiment that is the shipped one, to add a line to.
BASE = "extends: paper/point_surface\n"

#: A sweep of two runs over the shipped experiment.
SWEEP = """\
name: tiny
base: paper/point_surface
overrides: {task.duration: 0.5}
axes:
  - path: contact.friction.coefficient
    values: [0.1, 0.2]
metrics: [desired_x_drift_mm]
"""

#: A comparison of two variants of the shipped experiment.
COMPARE = """\
name: tiny
base: paper/point_surface
overrides: {task.duration: 0.5}
variants:
  - {name: a}
  - {name: b, overrides: {tool.mass: 50.0}}
metrics: [desired_x_drift_mm]
"""

#: A URDF of one revolute joint between two links: the smallest arm.
URDF = """\
<?xml version="1.0"?>
<robot name="one">
  <link name="base_link"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="flange"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="flange"/>
</robot>
"""


def laughs(levels: int = 9, *, item: str = "1", indent: str = "") -> str:
    """Flow lists of nine aliases of the one before, `levels` deep, each anchored as a list
    item: `[&l0 [1, ... 1], &l1 [*l0, ... *l0], ...]` expands to 9**levels values."""
    lists = [f"&l0 [{', '.join([item] * 9)}]"]
    lists += [f"&l{k} [{', '.join([f'*l{k - 1}'] * 9)}]" for k in range(1, levels)]
    return "[" + f",\n{indent}  ".join(lists) + "]"
