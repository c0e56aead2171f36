"""The demo's graph (field_sim, the four layers, risk_fusion, mppi_controller) over DDS, a short mission."""

import yaml

from lrm_nav.bringup import run
from lrm_nav.demo import bringup_spec
from lrm_nav.sim.world import generate_world
from lrm_nav.world_files import load_layout, write_world


def test_a_short_mission_is_reached_through_the_real_graph(tmp_path, ros_domain, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", str(ros_domain))
    world = generate_world(1, 1.0, load_layout())
    files = write_world(world, tmp_path / "world")
    # From the triage zone (facing east) 3 m south, then 2 m on to the east: two goals on clear ground
    # (seed 1 has a steep hill 5 m east of triage and mud to the north).
    (tmp_path / "missions.yaml").write_text(yaml.safe_dump({"missions": {"short": {
        "start": "triage", "goals": [[-24.0, -3.0], [-22.0, -4.0]], "timeout": 60.0}}}))
    spec = bringup_spec(world, files, "noisy_or", ["short"], 0.3, camera_size=(48, 36))
    spec["missions_file"] = str(tmp_path / "missions.yaml")
    path = tmp_path / "bringup.yaml"
    path.write_text(yaml.safe_dump(spec))
    code, results = run(path, log_dir=tmp_path / "logs", quiet=True)
    logs = "\n".join(p.read_text()[-2000:] for p in (tmp_path / "logs").glob("*.log"))
    assert code == 0, logs
    assert len(results) == 1 and results[0].reached and results[0].goals_reached == 2
    end = results[0].path[-1]
    assert abs(end[1] - -22.0) < 0.5 and abs(end[2] - -4.0) < 0.5
