"""Physics core: vehicle–ballastless track–subgrade coupled dynamics, standalone.

Imports numpy, scipy and numba only: never gymnasium, stable-baselines3, torch, matplotlib or
yaml (``tests/physics/test_layers.py`` enforces it). Scenario files are read by the I/O layer:
``from track_env.io.config_loader import load_config`` (or ``from track_env import load_config``).
"""

from __future__ import annotations

from track_env.physics.params import (
    ConcreteLayer,
    ConcreteParams,
    ConfigError,
    FastenerParams,
    IrregularitySpec,
    NumericsParams,
    RailParams,
    ScenarioConfig,
    SettlementSpec,
    SubgradeParams,
    TrackParams,
    VehicleParams,
)
from track_env.physics.static import StaticState
from track_env.physics.stiffness import stiffness_profile
from track_env.physics.system import PassResult, TrackCondition, TrackSystem

__all__ = [
    "ConcreteLayer",
    "ConcreteParams",
    "ConfigError",
    "FastenerParams",
    "IrregularitySpec",
    "NumericsParams",
    "PassResult",
    "RailParams",
    "ScenarioConfig",
    "SettlementSpec",
    "StaticState",
    "SubgradeParams",
    "TrackCondition",
    "TrackParams",
    "TrackSystem",
    "VehicleParams",
    "stiffness_profile",
]
