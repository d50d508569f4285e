"""mrr-toolkit: modular and reconfigurable robots with joint torque sensing.

From a pile of modules to a verified distributed controller: module catalog and xacro templates,
URDF assembly, exact rotor dynamics in Pinocchio, coupling terms and uncertainty bounds, robust
gains, closed-loop verification, Meshcat views and bound reports.

The Python API (see :mod:`mrr_toolkit.api`)::

    import mrr_toolkit as mrr

    scenario = mrr.scenario_for("paper_planar3", duration=2.0)
    print(mrr.bounds_for(scenario))        # the table of `mrr-config bounds`
    verdict = mrr.verify_scenario(scenario)  # print(verdict): the table of `mrr-config verify`
    verdict.plot().savefig("run.png")    # tracking error with its certified envelope

Every name is imported on first use, so ``import mrr_toolkit`` loads neither NumPy nor Pinocchio.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_EXPORTS = {
    "load_robot": "api", "robot_model": "api", "coupling_terms": "api", "scenario_for": "api",
    "bounds_for": "api", "verify_scenario": "api", "make_report": "api", "open_view": "api",
    "export_robot": "api",
    "RobotConfig": "config", "RobotModel": "model", "CouplingTerms": "coupling",
    "Scenario": "scenario", "BoundsReport": "bounds", "derive_bounds": "bounds",
    "Verdict": "verify", "SimResult": "simulate",
    "MRRError": "errors", "ConfigError": "errors", "InputFileError": "errors",
    "LimitError": "errors", "InfeasibleError": "errors",
}

__all__ = ["__version__", *_EXPORTS]

if TYPE_CHECKING:
    from .api import (bounds_for, coupling_terms, export_robot, load_robot, make_report,
                      open_view, robot_model, scenario_for, verify_scenario)
    from .bounds import BoundsReport, derive_bounds
    from .config import RobotConfig
    from .coupling import CouplingTerms
    from .errors import ConfigError, InfeasibleError, InputFileError, LimitError, MRRError
    from .model import RobotModel
    from .scenario import Scenario
    from .simulate import SimResult
    from .verify import Verdict


#: Submodules reachable as attributes without importing them first (``mrr.limits.using``).
_SUBMODULES = ("limits",)


def __getattr__(name: str):
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'mrr_toolkit' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # the next look-up does not come here
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
