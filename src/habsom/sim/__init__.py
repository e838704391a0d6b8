"""A small, fast 2D simulator standing in for the paper's Nomad 200 and its corridors.

A round robot with a ring of 16 sonars (Polaroid beams: a cone of rays, specular surfaces,
echo strength by reflector type) and a low infra-red ring that drives wall-following, in
environments read from TOML files. See ``docs/simulator.md``.

>>> from habsom.sim import load_environment, run_trial
>>> env = load_environment("A")
>>> sorted(env.features.items())[:2]
[('crack', 'crack'), ('door_1', 'door')]
>>> trial = run_trial(env, seed=0)
>>> trial.inputs.shape
(100, 16)
"""

from __future__ import annotations

from habsom.sim.environment import SHIPPED, Environment, load_environment, parse_environment
from habsom.sim.errors import EnvironmentFileError, SimulationParameterError
from habsom.sim.odometry import Odometry, OdometryDrift
from habsom.sim.robot import RobotParams
from habsom.sim.sensors import InfraredModel, SonarModel
from habsom.sim.trial import Trial, read_trial_csv, replay_trial, run_trial, write_trial_csv

__all__ = [
    "SHIPPED",
    "Environment",
    "EnvironmentFileError",
    "InfraredModel",
    "Odometry",
    "OdometryDrift",
    "RobotParams",
    "SimulationParameterError",
    "SonarModel",
    "Trial",
    "load_environment",
    "parse_environment",
    "read_trial_csv",
    "replay_trial",
    "run_trial",
    "write_trial_csv",
]
