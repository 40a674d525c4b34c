"""Frames, captures and demodulation: values against Eq. 1-4 computed here in NumPy, dtypes,
shapes, zero-copy views, errors, and round trips against the command line's files."""
import gc

import numpy as np
import pytest

import tofarm

H, W = 144, 176
C = 299792458.0


def synthetic_captures(seed=3, amplitude=800.0, offset=6000.0):
    rng = np.random.default_rng(seed)
    phi = rng.uniform(0.05, 2 * np.pi - 0.05, size=(H, W))
    return [np.round(offset + amplitude * np.sin(phi + k * np.pi / 2)).astype(np.uint16)
            for k in range(4)]


def test_demodulate_follows_eq_1_to_4():
    c = synthetic_captures()
    f = tofarm.demodulate(*c)
    c0, c1, c2, c3 = (x.astype(np.float64) for x in c)
    amplitude = 0.5 * np.hypot(c0 - c2, c1 - c3)
    offset = (c0 + c1 + c2 + c3) / 4
    phase = np.mod(np.arctan2(c0 - c2, c1 - c3), 2 * np.pi)
    distance = phase * C / (4 * np.pi * 30e6)
    np.testing.assert_allclose(f.amplitude, amplitude, rtol=1e-6)
    np.testing.assert_allclose(f.offset, offset, rtol=1e-6)
    np.testing.assert_allclose(f.distance, distance, rtol=1e-6, atol=5e-9)
    assert f.valid.all()
    # x, y, z lie along each pixel's ray at the radial distance, in front of the camera.
    np.testing.assert_allclose(np.sqrt(f.x.astype(np.float64)**2 + f.y**2 + f.z**2), f.distance,
                               rtol=1e-5)
    assert (f.z > 0).all()
    assert f.x[H // 2, 0] < 0 < f.x[H // 2, W - 1]  # x right
    assert f.y[0, W // 2] < 0 < f.y[H - 1, W // 2]  # y down


def test_frame_dtypes_and_shapes():
    f = tofarm.demodulate(*synthetic_captures())
    for name in ("amplitude", "offset", "distance", "x", "y", "z"):
        a = getattr(f, name)
        assert a.dtype == np.float32 and a.shape == (H, W), name
    assert f.flags.dtype == np.uint8 and f.flags.shape == (H, W)
    assert f.valid.dtype == np.bool_ and f.valid.shape == (H, W)
    assert (f.width, f.height) == (W, H)
    assert f.confidence is None and f.count is None and not f.averaged


def test_saturated_and_dim_pixels_are_invalid():
    c = synthetic_captures()
    c[0][10, 20] = 65535
    c[1][30, 40] = c[3][30, 40]
    c[0][30, 40] = c[2][30, 40]  # amplitude 0: below the threshold
    f = tofarm.demodulate(*c)
    assert not f.valid[10, 20] and f.flags[10, 20] & 2 and np.isnan(f.distance[10, 20])
    assert not f.valid[30, 40] and f.flags[30, 40] & 4 and np.isnan(f.z[30, 40])
    assert f.amplitude[10, 20] > 0  # an invalid pixel keeps its amplitude
    assert f.valid.sum() == H * W - 2


def test_views_share_the_frames_memory_and_keep_it_alive():
    f = tofarm.demodulate(*synthetic_captures())
    a, b = f.amplitude, f.amplitude
    assert np.shares_memory(a, b)  # two views of one C++ buffer, not two copies
    a[0, 0] = -1.0
    assert f.amplitude[0, 0] == -1.0
    distance = f.distance
    expected = distance.copy()
    del f
    gc.collect()
    np.testing.assert_array_equal(distance, expected)  # the view keeps the frame alive


def test_demodulate_raw_captures_without_copy_and_into_a_reused_frame():
    c = synthetic_captures()
    from_arrays = tofarm.demodulate(*c)
    raw = tofarm.simulate(tofarm.Scene.default())["captures"]
    assert raw.c0.dtype == np.uint16 and raw.c0.shape == (H, W)
    assert np.shares_memory(raw.c0, raw.c0)
    f = tofarm.demodulate(raw)
    again = tofarm.demodulate(raw, out=f)
    assert again is f
    reused = tofarm.demodulate(*c, out=f)
    np.testing.assert_array_equal(reused.distance, from_arrays.distance)


def test_non_contiguous_captures_are_accepted():
    c = synthetic_captures()
    wide = [np.repeat(x, 2, axis=1) for x in c]
    f = tofarm.demodulate(*(x[:, ::2] for x in wide))
    np.testing.assert_array_equal(f.distance, tofarm.demodulate(*c).distance)


def test_demodulate_errors_name_the_argument():
    c = synthetic_captures()
    with pytest.raises(ValueError, match=r"^demodulate: c2: expected a 2-D uint16 array"):
        tofarm.demodulate(c[0], c[1], c[2].astype(np.float64), c[3])
    with pytest.raises(ValueError, match=r"^demodulate: c1: shape \(144, 175\) differs from c0's"):
        tofarm.demodulate(c[0], c[1][:, :175], c[2], c[3])
    small = [x[:100, :100].copy() for x in c]
    with pytest.raises(ValueError):  # the C++ size check: the camera is 176 x 144
        tofarm.demodulate(*small)


def test_camera_model():
    cam = tofarm.CameraModel.sr4000()
    assert (cam.width, cam.height, cam.modulation_frequency_hz) == (W, H, 30e6)
    assert cam.unambiguous_range == pytest.approx(C / 60e6)


def test_read_raw_captures_round_trip_with_the_cli(cli, tmp_path):
    # `tofarm simulate` writes c0..c3.png; Python's simulate with the same scene and pose
    # renders the same captures, and demodulating them gives the same frame.
    pose = "shoulder=1400,elbow=1600"
    code, _, err = cli.run("simulate", "--pose", pose, "--out", tmp_path)
    assert code == 0, err
    raw = tofarm.read_raw_captures([tmp_path / f"c{k}.png" for k in range(4)])
    sim = tofarm.simulate(tofarm.Scene.default(), pose)
    for k in range(4):
        np.testing.assert_array_equal(getattr(raw, f"c{k}"), getattr(sim["captures"], f"c{k}"))
    np.testing.assert_array_equal(tofarm.demodulate(raw).distance, sim["frame"].distance)


def test_read_raw_captures_errors(tmp_path):
    with pytest.raises(ValueError, match="expected four paths"):
        tofarm.read_raw_captures([tmp_path / "c0.png"])
    with pytest.raises(RuntimeError, match="c0.png"):
        tofarm.read_raw_captures([tmp_path / f"c{k}.png" for k in range(4)])


def test_read_sr4000_matches_the_cli(cli, sr4000_frames):
    path = sr4000_frames[0]
    f = tofarm.read_sr4000(path)
    assert f.amplitude.shape == (H, W) and f.amplitude.dtype == np.float32
    assert f.confidence is not None and f.confidence.shape == (H, W)
    assert np.isnan(f.offset).all()
    info = cli.json("inspect", path)
    assert int(f.valid.sum()) == info["valid"]
    r = f.distance[f.valid]
    assert float(np.min(r)) == pytest.approx(info["range_m"]["min"], rel=1e-6)
    assert float(np.max(r)) == pytest.approx(info["range_m"]["max"], rel=1e-6)
    assert f.timestamp_s == pytest.approx(info["timestamp_s"])
    # Frame C: x right, y down; the file's x left, y up (checked through the valid z > 0).
    assert (f.z[f.valid] > 0).all()


def test_read_sr4000_errors_match_the_cli(cli, tmp_path):
    missing = tmp_path / "missing.dat"
    with pytest.raises(RuntimeError) as e:
        tofarm.read_sr4000(missing)
    assert str(e.value) == cli.error("inspect", missing)
    bad = tmp_path / "bad.dat"
    bad.write_text("% Calibrated Distance\n1\t2\n")
    with pytest.raises(RuntimeError) as e:
        tofarm.read_sr4000(bad)
    assert str(e.value) == cli.error("inspect", bad)


def test_average_frames(sr4000_frames):
    frames = [tofarm.read_sr4000(p) for p in sr4000_frames[:4]]
    avg = tofarm.average_frames(frames)
    assert avg.averaged and avg.count.dtype == np.uint16 and avg.count.max() == 4
    np.testing.assert_allclose(np.nanmean(np.stack([f.z for f in frames]), axis=0)[avg.valid],
                               avg.z[avg.valid], rtol=1e-5)
