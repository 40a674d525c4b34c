"""Scenes, simulate, find_targets and calibrate against the command line and the simulator's
truth; the GIL is released during the long calls."""
import threading
import time

import numpy as np
import pytest
import yaml

import tofarm


@pytest.fixture(scope="module")
def scene():
    return tofarm.Scene.default()


def test_simulate_truth_matches_truth_yaml(cli, scene, tmp_path):
    pose = "base=1600,shoulder=1450,wrist=1300"
    code, _, err = cli.run("simulate", "--pose", pose, "--out", tmp_path)
    assert code == 0, err
    want = yaml.safe_load((tmp_path / "truth.yaml").read_text())
    got = tofarm.simulate(scene, pose)["truth"]
    assert got["seed"] == want["seed"]
    assert got["pulses_us"] == pytest.approx(want["pulses_us"])
    assert got["joints_deg"] == pytest.approx(want["joints_deg"], abs=1e-9)
    assert set(got["targets_C_mm"]) == set(want["targets_C_mm"]) == {"shoulder", "elbow",
                                                                       "wrist", "tool"}
    for name, p in want["targets_C_mm"].items():
        np.testing.assert_allclose(got["targets_C_mm"][name], p, atol=1e-6)
    np.testing.assert_allclose(got["tcp_C_mm"], want["tcp_C_mm"], atol=1e-6)
    X = got["X_CB"]
    assert X.shape == (4, 4)
    np.testing.assert_allclose(X, np.linalg.inv(got["X_WC"]) @ got["X_WB"], atol=1e-12)
    np.testing.assert_allclose(X[:3, 3] * 1e3, want["X_CB"]["translation_mm"], atol=1e-6)


def test_simulate_seed_and_frames(scene):
    a = tofarm.simulate(scene, seed=5)["frame"]
    b = tofarm.simulate(scene, seed=5)["frame"]
    c = tofarm.simulate(scene, seed=6)["frame"]
    np.testing.assert_array_equal(a.distance, b.distance)
    assert not np.array_equal(a.distance[a.valid], c.distance[c.valid])
    avg = tofarm.simulate(scene, frames=4)["frame"]
    assert avg.averaged and avg.count.max() == 4
    assert np.nanmedian(avg.distance_std) > 0


def test_simulate_pose_errors(cli, scene):
    with pytest.raises(ValueError, match=r"^simulate: pose: 'shoulder=2600': outside the "
                                         r"shoulder servo's range \[500, 2500\] µs$"):
        tofarm.simulate(scene, {"shoulder": 2600})
    with pytest.raises(ValueError) as e:
        tofarm.simulate(scene, "knee=1500")
    assert str(e.value) == cli.error("simulate", "--pose", "knee=1500", "--out",
                                     "/nonexistent").replace("--pose", "pose")
    with pytest.raises(ValueError, match="frames: must be at least 1"):
        tofarm.simulate(scene, frames=0)


def test_scene_load_errors_match_the_cli(cli, tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text("seed: 4\ncamera: {positon_mm: [0, 900, 250]}\n")
    with pytest.raises(ValueError) as e:
        tofarm.Scene.load(path)
    assert str(e.value) == cli.error("simulate", "--scene", path, "--out", tmp_path / "out")
    assert "positon_mm" in str(e.value)
    path.write_text("seed: 4\n")
    s = tofarm.Scene.load(path)
    assert s.seed == 4 and s.source == str(path)
    s.seed = 9
    assert s.seed == 9


def test_find_targets_on_the_simulator_is_within_the_accuracy_bar(scene):
    sim = tofarm.simulate(scene, frames=50)
    found = tofarm.find_targets(sim["frame"], scene=scene)
    assert found["identified"], found["reason"]
    truth = sim["truth"]["targets_C_mm"]
    named = {t["name"]: t for t in found["targets"] if t["name"]}
    assert set(named) == set(truth)
    for name, t in named.items():
        assert t["p_C_mm"].shape == (3,) and t["sigma_mm"].shape == (3,)
        np.testing.assert_allclose(t["p_C"] * 1e3, t["p_C_mm"])
        assert np.linalg.norm(t["p_C_mm"] - truth[name]) < 0.3, name  # docs/targets.md's bar
        assert t["pixels"] > 10


def test_find_targets_matches_the_cli_on_real_frames(cli, sr4000_frames):
    for path in sr4000_frames[::4]:
        got = tofarm.find_targets(tofarm.read_sr4000(path))
        want = cli.json("targets", path, ok=(0, 3))
        assert len(got["targets"]) == len(want)
        for g, w in zip(got["targets"], want):
            assert g["name"] == w["name"]
            assert (g["pixels"], g["nan_pixels"]) == (w["pixels"], w["nan_pixels"])
            np.testing.assert_allclose(g["pixel"], w["pixel"], atol=1e-9)
            if g["has_position"]:
                np.testing.assert_allclose(g["p_C_mm"], w["p_C_mm"], atol=1e-9)


def test_find_targets_on_many_frames_and_errors(sr4000_frames):
    frames = [tofarm.read_sr4000(p) for p in sr4000_frames[:3]]
    many = tofarm.find_targets(frames)
    assert isinstance(many, list) and len(many) == 3
    for f, r in zip(frames, many):
        assert len(r["targets"]) == len(tofarm.find_targets(f)["targets"])
    with pytest.raises(ValueError):
        tofarm.find_targets(frames[0], threshold_method="nonsense")
    small = tofarm.CameraModel.sr4000()
    sim_frame = tofarm.simulate(tofarm.Scene.default())["frame"]
    assert tofarm.find_targets(sim_frame, camera=small)["components"] >= 0


def test_calibrate_matches_the_cli_and_releases_the_gil(cli_calibration, scene, tmp_path):
    path, want = cli_calibration
    result = {}
    ticks = 0
    worker = threading.Thread(target=lambda: result.update(tofarm.calibrate(scene)))
    start = time.monotonic()
    worker.start()
    while worker.is_alive():
        ticks += 1
        time.sleep(0.001)
    elapsed = time.monotonic() - start
    # The main thread ran throughout: a call holding the GIL would have frozen this loop.
    assert elapsed > 0.2 and ticks > elapsed / 0.01, (ticks, elapsed)
    report, cal = result["report"], result["calibration"]
    assert set(report) == set(want) - {"output"}
    assert report["accepted"] and report["refusals"] == []
    assert report["tofarm_version"] == want["tofarm_version"] == tofarm.__version__
    # Same scene, same seed, same code: the same calibration as `tofarm calibrate`.
    np.testing.assert_allclose(report["base_point_mm"], want["base_point_mm"], atol=1e-6)
    assert report["validation"]["rms_mm"] == pytest.approx(want["validation"]["rms_mm"], abs=1e-6)
    for g, w in zip(report["servos"], want["servos"]):
        assert g["joint"] == w["joint"]
        assert g["gain_deg_per_us"] == pytest.approx(w["gain_deg_per_us"], rel=1e-9)
    np.testing.assert_allclose(cal.X_CB, tofarm.Calibration.load(path).X_CB, atol=1e-9)
    assert cal.source == "simulator: embedded default scene, seed 1"
    # Its X_CB is near the simulator's truth.
    truth = tofarm.simulate(scene)["truth"]["X_CB"]
    assert np.linalg.norm(cal.X_CB[:3, 3] - truth[:3, 3]) < 1e-3
    # Saved and read back, it records the version.
    cal.save(tmp_path / "c.yaml")
    assert f"tofarm_version: {tofarm.__version__}" in (tmp_path / "c.yaml").read_text()
    # (the file keeps 12 significant digits)
    np.testing.assert_allclose(tofarm.Calibration.load(tmp_path / "c.yaml").X_CB, cal.X_CB,
                               atol=1e-11)


def test_goto_matches_the_cli_and_lands_near_the_target(cli, cli_calibration, scene):
    path, _ = cli_calibration
    cal = tofarm.Calibration.load(path)
    target = [-180.0, -20.0, 880.0]
    got = tofarm.goto(scene, cal, target)
    want = cli.json("goto", "--calibration", path, "--target-mm", *[str(v) for v in target])
    assert got["reachable"] and want["reachable"]
    assert got["reason"] is None
    assert got["pulse_us"] == pytest.approx(want["pulse_us"])
    assert len(got["iterations"]) == len(want["iterations"])
    np.testing.assert_allclose(got["truth_tcp_C_mm"], want["truth_tcp_C_mm"], atol=1e-6)
    assert got["landed_error_mm"] == pytest.approx(want["landed_error_mm"], abs=1e-6)
    assert got["landed_error_mm"] < 1.0
    # The base frame: the same point expressed in B lands in the same place.
    X_BC = np.linalg.inv(cal.X_CB)
    p_B = (X_BC @ np.array([*target, 1000.0]) / 1000.0)[:3] * 1000.0
    base = tofarm.goto(scene, cal, p_B, frame="base", pitch_deg=got["pitch_deg"])
    assert base["pulse_us"] == pytest.approx(got["pulse_us"])


def test_goto_refuses_with_a_reason_and_bad_input_raises(cli_calibration, scene):
    cal = tofarm.Calibration.load(cli_calibration[0])
    far = tofarm.goto(scene, cal, [900.0, 0.0, 0.0], frame="base")
    assert not far["reachable"]
    assert "no gripper pitch" in far["reason"]
    assert far["moves"] == 0
    with pytest.raises(ValueError, match="frame"):
        tofarm.goto(scene, cal, [0.0, 0.0, 900.0], frame="world")
    with pytest.raises(ValueError, match="target_mm"):
        tofarm.goto(scene, cal, [0.0, 0.0])


def test_pick_grasps_the_papers_cylinder_where_the_naive_control_pushes(cli_calibration):
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[2]
    scene = tofarm.Scene.load(root / "scenes" / "pick_cylinder.yaml")
    cal = tofarm.Calibration.load(cli_calibration[0])
    grasp = tofarm.pick(scene, cal)
    assert grasp["found"] and grasp["attempted"]
    assert grasp["grasped"], grasp
    assert grasp["lifted_mm"] > 40
    assert grasp["axis_error_mm"] < 2.0
    naive = tofarm.pick(scene, cal, naive=True)
    assert naive["found"] and not naive["grasped"], naive
    assert naive["pushed_mm"] > 10
