"""Picks from Python: the same verdict as `pickplan pick` for the same scenario and seed."""
import pytest

import pickplan
from conftest import cli_json


def test_pick_matches_the_cli(src):
    scenario = str(src / "data/scenarios/panda_table_pick.yaml")
    r = pickplan.pick(scenario, seed=2)
    cli = cli_json(src, "pick", scenario, "--seed", "2")
    assert r["status"] == cli["status"] == "success", r["message"]
    assert r["part"] == cli["part"] and r["counts"] == cli["counts"]
    assert r["grasp"]["rank"] == cli["grasp"]["rank"]
    assert r["grasp"]["epsilon"] == pytest.approx(cli["grasp"]["epsilon"], rel=1e-12)
    assert r["grasp"]["force_closure"] == cli["grasp"]["force_closure"]
    assert r["grasp"]["turn_deg"] == pytest.approx(cli["grasp"]["turn_deg"], abs=1e-9)
    assert r["simulation"]["success"]
    assert r["approach"]["points"] and r["lift"]["points"]
    with pytest.raises(pickplan.InputError, match="gear"):
        pickplan.pick(scenario, object="gear")


def test_replay_gives_the_pipelines_verdict(src):
    plan = pickplan.pick(str(src / "data/scenarios/fdm_unloading.yaml"), position="left",
                         gripper="soft_gripper")
    assert plan["status"] == "success", plan["message"]
    r = pickplan.replay_pick(plan)
    assert r["same_verdict"] and r["success"]
    assert r["rise_m"] == plan["simulation"]["rise_m"]
    assert r["max_translation_m"] == plan["simulation"]["max_translation_m"]
    with pytest.raises(ValueError, match="approach"):
        pickplan.replay_pick({k: v for k, v in plan.items() if k != "approach"})
