"""Shared fixtures: the project's robot models."""


import pytest

from wbc.mjcf import load_robot_model
from wbc.model import RobotModel
from wbc.resources import data_root

ROOT = data_root()  # the shipped robots/, tasks/, scenarios/ (package data)
ROBOTS = {
    "wam": ROOT / "robots/wam/wam.xml",
    "planar_biped": ROOT / "robots/planar_biped/planar_biped.xml",
    "two_link": ROOT / "robots/two_link/two_link.xml",
    "rp_arm": ROOT / "robots/rp_arm/rp_arm.xml",
}


@pytest.fixture(scope="session")
def wam() -> RobotModel:
    return load_robot_model(ROBOTS["wam"])
