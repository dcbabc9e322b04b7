"""Bad servo sections are SpecErrors naming the key path."""

import copy
from pathlib import Path

import pytest
import yaml

from graspplan.errors import SpecError
from graspplan.servo import run_servo
from graspplan.servo.run import build_system
from graspplan.spec import load_job, parse_job

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
BASE = yaml.safe_load((CONFIGS / "servo_two_fingers.yaml").read_text())


def _edit(change):
    data = copy.deepcopy(BASE)
    change(data)
    return data


def _set(path, value):
    def change(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return change


def _delete(path):
    def change(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]

    return change


CASES = [
    (_set(["servo", "fingers", 0, "objekt"], [0.0, 0.0]), "servo.fingers[0].objekt", "unknown key"),
    (_set(["servo", "gain"], "fast"), "servo.gain", ""),
    (_set(["servo", "gain"], -0.5), "servo.gain", "greater than 0"),
    (_set(["servo", "fingertip_radius"], 0.0), "servo.fingertip_radius", "greater than 0"),
    (_delete(["servo", "fingertip_radius"]), "servo.fingertip_radius", "required key is missing"),
    (_set(["servo", "fingers", 1, "object"], [0.0]), "servo.fingers[1].object[1]", ""),
    (_set(["servo", "fingers", 1, "angle"], "0"), "servo.fingers[1].angle", ""),
    (_set(["servo", "time_step"], float("nan")), "servo.time_step", ""),
    (_set(["servo", "record_every"], 0), "servo.record_every", ""),
    (_delete(["servo", "motion", "duration"]), "servo.motion", "twist and duration"),
    (_set(["servo", "motion", "twist"], [0, 0, 1]), "servo.motion.twist[3]", ""),
    (
        _set(["servo", "motion"], {"waypoints": [{"time": 0.0, "position": [0, 0, 0]}, {"time": 0.0, "position": [0, 0, 1]}]}),
        "servo.motion",
        "increase strictly",
    ),
    (
        _set(["servo", "motion"], {"waypoints": [{"time": 1.0, "position": [0, 0, 0]}, {"time": 2.0, "position": [0, 0, 1]}]}),
        "servo.motion",
        "time 0",
    ),
    (_set(["servo", "forces"], {"desired": [1.0, 2.0], "compliance": 0.1}), "servo.forces.stiffness", "required"),
    (_set(["servo", "forces"], {"desired": [1.0, -2.0], "compliance": 0.1, "stiffness": 1.0}), "servo.forces.desired[1]", ""),
]


@pytest.mark.parametrize("change, key, message", CASES)
def test_bad_values_name_their_key(change, key, message):
    with pytest.raises(SpecError) as caught:
        parse_job(_edit(change), "job.yaml")
    assert caught.value.key == key
    assert message in caught.value.message
    assert str(caught.value).startswith(f"job.yaml: {key}: ")


CROSS = [
    (_set(["contacts", "count"], 3), "servo.fingers", "one entry per contact"),
    (_set(["servo", "forces"], {"desired": [1.0], "compliance": 0.1, "stiffness": 1.0}), "servo.forces.desired", "one entry per finger"),
    (_set(["servo", "time_step"], 20.0), "servo.time_step", "longer than the motion"),
    (_set(["servo", "time_step"], 0.5), "servo.time_step", "at most"),
    (_set(["servo", "time_step"], 1e-7), "servo.time_step", "steps"),
    (_set(["quality"], "distance"), "quality", "simplified_analytic_center"),
    (_set(["servo", "fingers", 1, "object"], [1.5707, 0.0]), "servo.fingers[1].object", "pole"),
    (_set(["servo", "fingers", 0, "finger"], [-1.5707, 0.0]), "servo.fingers[0].finger", "pole"),
    (_delete(["servo"]), "servo", "needs a servo section"),
]


@pytest.mark.parametrize("change, key, message", CROSS)
def test_inconsistent_sections_name_their_key(change, key, message):
    job = parse_job(_edit(change), "job.yaml")
    with pytest.raises(SpecError) as caught:
        build_system(job, "job.yaml")
    assert caught.value.key == key
    assert message in caught.value.message


def test_configs_load_with_defaults_filled_in():
    for name in ("servo_two_fingers.yaml", "servo_three_fingers.yaml"):
        job = load_job(CONFIGS / name)
        assert job.servo.time_step == 0.001 and job.servo.gain == 0.5
        assert job.servo.fingertip_radius == 20.0
        assert job.servo.motion.twist == (0.0, 0.0, 10.0, 0.0, 0.0, 0.0)
        assert len(job.servo.fingers) == job.contacts.count
        build_system(job, name)


def test_a_job_without_servo_still_parses():
    data = _edit(_delete(["servo"]))
    assert parse_job(data).servo is None
    with pytest.raises(SpecError):
        run_servo(parse_job(data))
