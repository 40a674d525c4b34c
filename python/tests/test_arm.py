"""ArmModel and Calibration: fk and ik against `tofarm fk/ik --json`, FK(IK(x)) = x over a
grid, and the command line's error messages."""
import itertools

import numpy as np
import pytest

import tofarm

POSES = ["base=1500", "base=1300,shoulder=1400,elbow=1700,wrist=1200",
         "base=1800,shoulder=1650,elbow=1250,wrist=1600,gripper=1100"]


@pytest.mark.parametrize("pose", POSES)
def test_fk_matches_the_cli(cli, pose):
    got = tofarm.ArmModel.al5d().fk(pose)
    want = cli.json("fk", "--pulse", pose)
    assert got["frame"] == want["frame"] == "base"
    assert got["tcp_mm"].dtype == np.float64 and got["tcp_mm"].shape == (3,)
    np.testing.assert_allclose(got["tcp_mm"], want["tcp_mm"], rtol=0, atol=1e-9)
    assert set(got["targets_mm"]) == set(want["targets_mm"])
    for name, p in want["targets_mm"].items():
        np.testing.assert_allclose(got["targets_mm"][name], p, rtol=0, atol=1e-9)


def test_fk_takes_a_dict_a_string_or_a_sequence():
    arm = tofarm.ArmModel.al5d()
    a = arm.fk({"base": 1300, "shoulder": 1400, "elbow": 1700, "wrist": 1200})["tcp_mm"]
    b = arm.fk("base=1300,shoulder=1400,elbow=1700,wrist=1200")["tcp_mm"]
    c = arm.fk([1300, 1400, 1700, 1200])["tcp_mm"]
    d = arm.fk(np.array([1300, 1400, 1700, 1200, 1500.0]))["tcp_mm"]
    for x in (b, c, d):
        np.testing.assert_array_equal(a, x)
    # Joints not named stay at 1500 µs.
    np.testing.assert_array_equal(arm.fk({})["tcp_mm"], arm.fk("base=1500")["tcp_mm"])


@pytest.mark.parametrize("target,pitch", [((200, 50, 100), -30), ((150, -120, 40), -90),
                                          ((250, 0, 200), 0)])
def test_ik_matches_the_cli(cli, target, pitch):
    got = tofarm.ArmModel.al5d().ik(target, pitch)
    want = cli.json("ik", "--target-mm", *target, "--pitch-deg", pitch)
    assert got["reachable"] is want["reachable"] is True
    assert got["branch"] == want["branch"]
    assert got["reason"] is None and want["reason"] is None
    for joint in ("base", "shoulder", "elbow", "wrist"):
        assert got["pulse_us"][joint] == pytest.approx(want["pulse_us"][joint], abs=1e-9)
        assert got["joints_deg"][joint] == pytest.approx(want["joints_deg"][joint], abs=1e-9)


def test_unreachable_ik_gives_the_clis_reason(cli):
    got = tofarm.ArmModel.al5d().ik([900, 0, 0], 0)
    want = cli.json("ik", "--target-mm", 900, 0, 0, "--pitch-deg", 0, ok=(3,))
    assert got["reachable"] is False and got["pulse_us"] is None
    assert got["reason"] == want["reason"]
    assert "beyond reach" in got["reason"]


def test_fk_of_ik_returns_the_target_over_a_grid():
    arm = tofarm.ArmModel.al5d()
    solved = 0
    for x, y, z, pitch in itertools.product([120, 200, 280], [-150, 0, 150], [-20, 80, 180],
                                            [-60, -30, 0]):
        r = arm.ik([x, y, z], pitch)
        if not r["reachable"]:
            continue
        solved += 1
        np.testing.assert_allclose(arm.fk(r["pulse_us"])["tcp_mm"], [x, y, z], atol=1e-6)
    assert solved >= 40  # most of the 81 points are inside the AL5D's reach


def test_fk_range_error_is_the_clis(cli):
    with pytest.raises(ValueError) as e:
        tofarm.ArmModel.al5d().fk("elbow=2600")
    message = cli.error("fk", "--pulse", "elbow=2600")
    # The same message, naming the Python argument where the command line names its flag.
    assert message.startswith("fk: --pulse: ")
    assert str(e.value) == message.replace("fk: --pulse: ", "fk: pulse_us: ")
    assert "'elbow=2600'" in str(e.value) and "[500, 2500]" in str(e.value)


def test_fk_parse_errors_are_the_clis(cli):
    for bad in ("base=1500,knee=1500", "shoulder=14x0", "wrist=1500,wrist=1600"):
        with pytest.raises(ValueError) as e:
            tofarm.ArmModel.al5d().fk(bad)
        assert str(e.value) == cli.error("fk", "--pulse", bad).replace("--pulse", "pulse_us")
    with pytest.raises(ValueError, match="unknown joint 'knee'"):
        tofarm.ArmModel.al5d().fk({"knee": 1500})


def test_ik_input_errors():
    arm = tofarm.ArmModel.al5d()
    with pytest.raises(ValueError, match=r"^ik: target_mm: expected three numbers"):
        arm.ik([1, 2], 0)
    with pytest.raises(ValueError, match=r"^ik: target_mm: expected finite numbers"):
        arm.ik([1, 2, float("nan")], 0)
    with pytest.raises(ValueError, match=r"^ik: frame='camera' needs a Calibration"):
        arm.ik([200, 0, 100], 0, frame="camera")
    with pytest.raises(ValueError, match=r"^ik: branch: 'sideways'"):
        arm.ik([200, 0, 100], 0, branch="sideways")


def test_arm_model_load_and_its_errors_match_the_cli(cli, tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text("links_mm: {wrist_tool: 120}\n")
    arm = tofarm.ArmModel.load(path)
    assert arm.links_mm["wrist_tool"] == 120
    np.testing.assert_allclose(arm.fk("base=1500")["tcp_mm"],
                               cli.json("fk", "--arm", path, "--pulse", "base=1500")["tcp_mm"])
    path.write_text("links_mm: {wrist_tol: 120}\n")
    with pytest.raises(ValueError) as e:
        tofarm.ArmModel.load(path)
    assert str(e.value) == cli.error("fk", "--arm", path, "--pulse", "base=1500")
    assert "wrist_tol" in str(e.value)


def test_calibration_fk_and_ik_in_both_frames_match_the_cli(cli, cli_calibration):
    path, _ = cli_calibration
    cal = tofarm.Calibration.load(path)
    X_CB = cal.X_CB
    assert X_CB.shape == (4, 4) and X_CB.dtype == np.float64
    np.testing.assert_allclose(X_CB[:3, :3] @ X_CB[:3, :3].T, np.eye(3), atol=1e-9)
    np.testing.assert_array_equal(X_CB[3], [0, 0, 0, 1])
    p_B = np.array([220.0, -60.0, 90.0])
    p_C = (X_CB[:3, :3] @ (p_B * 1e-3) + X_CB[:3, 3]) * 1e3
    ik = cal.ik(p_C, -20, frame="camera")
    want = cli.json("ik", "--calibration", path, "--frame", "camera", "--target-mm",
                    *(repr(v) for v in p_C), "--pitch-deg", -20)
    assert ik["reachable"] and want["reachable"]
    for joint, us in want["pulse_us"].items():
        assert ik["pulse_us"][joint] == pytest.approx(us, abs=1e-6)
    for frame, expected in (("camera", p_C), ("base", p_B)):
        fk = cal.fk(ik["pulse_us"], frame=frame)
        assert fk["frame"] == frame
        np.testing.assert_allclose(fk["tcp_mm"], expected, atol=1e-6)
        pulses = ",".join(f"{j}={us!r}" for j, us in ik["pulse_us"].items())
        np.testing.assert_allclose(
            fk["tcp_mm"], cli.json("fk", "--calibration", path, "--frame", frame,
                                   "--pulse", pulses)["tcp_mm"], atol=1e-9)


def test_calibration_load_errors_match_the_cli(cli, cli_calibration, tmp_path):
    path, _ = cli_calibration
    bad = tmp_path / "bad.yaml"
    bad.write_text(path.read_text().replace("format: tofarm-calibration/1",
                                            "format: tofarm-calibration/9"))
    with pytest.raises(ValueError) as e:
        tofarm.Calibration.load(bad)
    assert str(e.value) == cli.error("fk", "--calibration", bad, "--pulse", "base=1500")
    with pytest.raises(RuntimeError):
        tofarm.Calibration.load(tmp_path / "missing.yaml")


def test_pulse_values_must_be_finite_numbers():
    arm = tofarm.ArmModel.al5d()
    with pytest.raises(ValueError, match=r"^fk: pulse_us: shoulder: expected a number of µs, "
                                         r"got 'x'$"):
        arm.fk({"shoulder": "x"})
    with pytest.raises(ValueError, match=r"^fk: pulse_us: elbow: expected a finite number"):
        arm.fk([1500, 1500, float("nan"), 1500])
    with pytest.raises(ValueError, match=r"^fk: pulse_us: expected a dict"):
        arm.fk([1500, 1500])
