"""The robot model both sides use: the arm from its URDF, its kinematics, the mount geometry.

The controller keeps its own `pin.Data` of it (docs/design.md §4); the simulated world builds
its plant from the same model. Neither side's internals live here.
"""
