"""mrr-toolkit: modular and reconfigurable robots with joint torque sensing.

From a pile of modules to a verified distributed controller: module catalog and xacro templates,
URDF assembly, exact rotor dynamics in Pinocchio, coupling terms and uncertainty bounds, robust
gains, closed-loop verification, Meshcat views and bound reports.
"""

__version__ = "0.1.0"
