"""Hand-made per-step records with the keys of ``info["hri"]``, SI units."""

from __future__ import annotations

from typing import Any

import pytest


def transient(region: str, speed: float, energy: float, limit: float,
              exceeded: bool) -> dict[str, Any]:
    """An ISO/TS 15066 transient assessment as the env gives it on a robot-caused onset."""
    return {"region": region, "relative_speed_mps": speed, "permissible_speed_mps": 0.5,
            "energy_j": energy, "energy_limit_j": limit, "robot_effective_mass_kg": 5.0,
            "human_effective_mass_kg": 0.6, "exceeded": exceeded}


def record(t: float, force: float = 0.0, region: str | None = None, robot: bool = False,
           closest: bool | None = None, iso: dict[str, Any] | None = None,
           distance: float = 0.2, robot_speed: float = 0.0,
           human_speed: float = 0.0) -> dict[str, Any]:
    """One step's record; ``force`` > 0 is a contact, ``robot`` says it is robot-caused."""
    contact = force > 0.0
    return {"time": t, "min_distance": distance if not contact else -0.002,
            "closest_pair": ("r_hand", "RightHand") if contact else None,
            "contact": contact, "contact_force": force,
            "contact_region": region if contact else None,
            "robot_moving_at_contact": contact,          # legacy, speed based: always moving
            "robot_caused": robot, "robot_caused_at_closest": robot if closest is None else closest,
            "robot_normal_speed": robot_speed, "human_normal_speed": human_speed,
            "iso_transient": iso, "ee_speed": 0.1, "task_progress": t / 10.0,
            "scale": 1.0, "binding_pair": None, "fault": None}


@pytest.fixture
def records() -> list[dict[str, Any]]:
    """An episode of 8 steps (0.02 s):

    0: free; 1: the human presses into the robot with a huge solver force (5000 N, chest);
    2: robot-caused onset on the hand (transient assessment, not exceeded, 0.3 m/s, E/E_max 0.5);
    3: robot-caused, 200 N on the hand (> 140 N quasi-static), not at the deepest contact;
    4: robot-caused, 100 N; 5: free; 6: robot-caused onset on the forearm (transient exceeded,
    0.8 m/s, E/E_max 2.0); 7: human-caused 300 N on the face (> 65 N).
    """
    return [
        record(0.02),
        record(0.04, 5000.0, "chest", human_speed=0.4),
        record(0.06, 50.0, "hand_fingers", robot=True, robot_speed=0.3,
               iso=transient("hand_fingers", 0.3, 0.1, 0.2, False)),
        record(0.08, 200.0, "hand_fingers", robot=True, closest=False, robot_speed=0.2),
        record(0.10, 100.0, "hand_fingers", robot=True, robot_speed=0.1),
        record(0.12, distance=0.01),
        record(0.14, 30.0, "lower_arm", robot=True, robot_speed=0.8,
               iso=transient("lower_arm", 0.8, 0.5, 0.25, True)),
        record(0.16, 300.0, "face", human_speed=1.0),
    ]
