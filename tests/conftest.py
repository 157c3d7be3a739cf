"""Shared fixtures: the project's robot models."""

from pathlib import Path

import pytest

from wbc.model import RobotModel

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = {
    "wam": ROOT / "robots/wam/wam.xml",
    "planar_biped": ROOT / "robots/planar_biped/planar_biped.xml",
    "two_link": ROOT / "robots/two_link/two_link.xml",
    "rp_arm": ROOT / "robots/rp_arm/rp_arm.xml",
}


@pytest.fixture(scope="session")
def wam() -> RobotModel:
    return RobotModel.from_mjcf(ROBOTS["wam"])
