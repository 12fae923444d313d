"""Tests of the gombf Python module (run by ctest as `python_module`, see src/python/CMakeLists.txt).

The face model is found like the C++ tests find it (tests/model_fixture.cc): $GOMBF_MODEL, else
../shared/data/ict-facekit imported once into the build tree; the tracker is a small one trained here with
the CLI on synthetic images of that model (seconds), so no trained tracker has to exist on the machine.
The real frames come from ../shared/data/video; tests that need what is missing skip, naming the path.
"""

import math
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import gombf

SOURCE_DIR = Path(os.environ.get("GOMBF_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY_DIR = Path(os.environ.get("GOMBF_BINARY_DIR", SOURCE_DIR / "build" / "release"))
SHARED_DIR = Path(os.environ.get("GOMBF_SHARED_DIR", SOURCE_DIR.parent / "shared"))
CLI = Path(os.environ.get("GOMBF_CLI", BINARY_DIR / "gombf"))
VIDEO = SHARED_DIR / "data" / "video" / "bbaf2n.mpg"


def run_cli(*arguments):
    completed = subprocess.run([str(CLI), *map(str, arguments)], capture_output=True, text=True)
    assert completed.returncode == 0, f"gombf {' '.join(map(str, arguments))}:\n{completed.stdout}{completed.stderr}"


def shared_path(relative):
    path = SHARED_DIR / relative
    if not path.exists():
        pytest.skip(f"missing {path} (the shared data set is not on this machine)")
    return path


@pytest.fixture(scope="session")
def model_path():
    env = os.environ.get("GOMBF_MODEL")
    if env and Path(env).exists():
        return Path(env)
    ict = SHARED_DIR / "data" / "ict-facekit"
    if not ict.exists():
        pytest.skip(f"missing {ict} and $GOMBF_MODEL is not set (no face model on this machine)")
    # The file the C++ model fixture writes, re-imported when the model layer was rebuilt after it.
    path = BINARY_DIR / "test-ict-face-model.gfm"
    library = BINARY_DIR / "libgombf_model.a"
    if not path.exists() or (library.exists() and path.stat().st_mtime < library.stat().st_mtime):
        run_cli("model", "import-ict", ict, "-o", path)
    return path


@pytest.fixture(scope="session")
def model(model_path):
    return gombf.FaceModel(model_path)


@pytest.fixture(scope="session")
def tracker_path(model_path, tmp_path_factory):
    """A two-stage cascade trained on 40 synthetic images of the model: enough to track, made in seconds."""
    work = tmp_path_factory.mktemp("tracker")
    run_cli("synth", "images", "--model", model_path, "--style", "phong", "--count", 40, "--size", 200,
            "--out", work / "syn", "--threads", 2, "--seed", 5)
    tracker = work / "small.gmbf"
    run_cli("train", "--model", model_path, "--data", work / "syn" / "train.gds", "--stages", 2, "--ferns", 8,
            "--depth", 4, "--features", 100, "--starts", "4,2,2", "--no-scaled-views", "--threads", 2,
            "--out", tracker)
    return tracker


@pytest.fixture(scope="module")
def shared_tracker(model, tracker_path):
    """One tracker for the tests that only check arguments (each real run gets its own)."""
    return gombf.FaceTracker(model, tracker_path)


@pytest.fixture(scope="session")
def video_frames():
    """The first 12 frames of a GRID clip (a face, 360×288), decoded by the module itself."""
    source = gombf.FrameSource(shared_path("data/video/bbaf2n.mpg"))
    frames = []
    for image, timestamp_ms in source:
        frames.append((image, timestamp_ms))
        if len(frames) == 12:
            break
    return frames


def grey(image):
    return (image[..., 0] * 0.114 + image[..., 1] * 0.587 + image[..., 2] * 0.299).round().astype(np.uint8)


def test_import_and_arkit_names():
    assert gombf.__version__
    names = gombf.arkit_blendshape_names()
    assert len(names) == 52 and len(set(names)) == 52
    assert "jawOpen" in names and "eyeBlinkLeft" in names and "tongueOut" in names
    assert all(name[0].islower() and "_" not in name for name in names)


def test_face_model(model, model_path):
    assert model.path == model_path
    assert model.num_vertices > 10000
    assert len(model.expression_names) == 53
    triangles = model.triangles
    assert triangles.dtype == np.int32 and triangles.shape[1] == 3
    assert 0 <= triangles.min() and triangles.max() < model.num_vertices


def test_frame_source(video_frames):
    source = gombf.FrameSource(VIDEO)
    assert source.frame_count == 75
    assert source.fps == pytest.approx(25)
    assert source.frame_size == (360, 288)
    image, timestamp_ms = video_frames[1]
    assert image.shape == (288, 360, 3) and image.dtype == np.uint8 and image.flags.c_contiguous
    assert timestamp_ms == pytest.approx(40)


def test_blank_image_has_no_face(model, tracker_path):
    tracker = gombf.FaceTracker(model, tracker_path)
    for blank in (np.zeros((480, 640, 3), np.uint8), np.full((480, 640), 128, np.uint8)):
        result = tracker.track(blank, 0.0)
        assert result.success is False
        assert result.source == "none"
        assert result.landmarks is None and result.blendshapes is None and result.rotation_deg is None
        assert result.translation_cm is None and result.expressions is None
        with pytest.raises(ValueError, match="has no face"):
            result.vertices()
        assert "success=False" in repr(result)


def test_real_frame_shapes_and_dtypes(model, tracker_path, video_frames):
    tracker = gombf.FaceTracker(model, tracker_path)
    results = [tracker.track(image, timestamp_ms) for image, timestamp_ms in video_frames]
    first = results[0]
    assert first.success, first.failure_reason
    assert first.source == "initialised"
    assert 0.0 <= first.confidence <= 1.0
    assert first.frame_number == 1 and first.timestamp_ms == 0.0

    landmarks = first.landmarks
    assert landmarks.shape == (68, 2) and landmarks.dtype == np.float64
    height, width = video_frames[0][0].shape[:2]
    assert (landmarks[:, 0] > 0).all() and (landmarks[:, 0] < width).all()
    assert (landmarks[:, 1] > 0).all() and (landmarks[:, 1] < height).all()
    eye_distance = np.linalg.norm(landmarks[36] - landmarks[45])
    assert 30 < eye_distance < 150  # the GRID speaker's face, about 70 px between the outer eye corners

    blendshapes = first.blendshapes
    assert list(blendshapes) == gombf.arkit_blendshape_names()
    assert all(isinstance(v, float) and 0.0 <= v <= 1.0 for v in blendshapes.values())
    assert len(first.expressions) == 53 and set(first.expressions) == set(model.expression_names)

    rotation, translation = first.rotation_deg, first.translation_cm
    assert len(rotation) == 3 and all(isinstance(v, float) and abs(v) < 45 for v in rotation)  # a frontal speaker
    assert len(translation) == 3 and translation[2] > 10  # in front of the camera, cm

    vertices = first.vertices()
    assert vertices.shape == (model.num_vertices, 3) and vertices.dtype == np.float32
    assert np.isfinite(vertices).all() and (vertices[:, 2] > 0).all()
    in_model = first.vertices(frame="model")
    assert in_model.shape == vertices.shape and not np.allclose(in_model, vertices)
    with pytest.raises(ValueError, match="'camera' or 'model'"):
        first.vertices(frame="world")

    # The mesh's landmark vertices project onto the reported landmarks (pinhole f = 1000 px at 640 px
    # width, principal point at the centre: the default camera).
    focal = 1000.0 * width / 640
    projected = vertices[:, :2] * focal / vertices[:, 2:3] + np.array([width / 2, height / 2])
    nearest = np.min(np.linalg.norm(projected[None, :, :] - landmarks[:, None, :], axis=2), axis=1)
    assert np.median(nearest) < 0.1 * eye_distance

    # The two-stage synthetic tracker may lose this real face for a frame and find it again (a fresh
    # initialisation), so most of the later frames, not all, are tracked ones.
    later = [r for r in results[1:] if r.success]
    assert later, [r.failure_reason for r in results]
    assert all(r.source in ("tracked", "initialised") for r in later)
    assert sum(r.source == "tracked" for r in later) >= 0.75 * len(later)
    assert tracker.summary()["frames"] == len(video_frames)


def test_grey_frames_track_too(model, tracker_path, video_frames):
    tracker = gombf.FaceTracker(model, tracker_path)
    result = tracker.track(grey(video_frames[0][0]), 0.0)
    assert result.success, result.failure_reason
    assert result.landmarks.shape == (68, 2)


def test_a_crop_of_a_larger_frame_is_taken_without_copying(model, tracker_path, video_frames):
    """Rows with a step (a slice of a larger array) are fine; the result equals that of a contiguous copy."""
    image = video_frames[0][0]
    padded = np.zeros((image.shape[0] + 20, image.shape[1] + 30, 3), np.uint8)
    padded[10:-10, 20:-10] = image
    crop = padded[10:-10, 20:-10]
    assert not crop.flags.c_contiguous
    a = gombf.FaceTracker(model, tracker_path).track(crop, 0.0)
    b = gombf.FaceTracker(model, tracker_path).track(np.ascontiguousarray(crop), 0.0)
    assert a.success and b.success
    np.testing.assert_array_equal(a.landmarks, b.landmarks)


def test_two_threads_each_with_their_own_tracker(model, tracker_path, video_frames):
    """Each thread tracks the clip with its own tracker; both get what one tracker gets alone."""
    reference_tracker = gombf.FaceTracker(model, tracker_path)
    reference = [reference_tracker.track(image, t) for image, t in video_frames]
    trackers = [gombf.FaceTracker(model, tracker_path) for _ in range(2)]
    outputs = [None, None]
    errors = []

    def work(index):
        try:
            outputs[index] = [trackers[index].track(image, t) for image, t in video_frames]
        except Exception as error:  # noqa: BLE001 (reported below, with the thread)
            errors.append((index, error))

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    for output in outputs:
        assert [r.success for r in output] == [r.success for r in reference]
        for mine, theirs in zip(output, reference):
            if theirs.success:
                np.testing.assert_array_equal(mine.landmarks, theirs.landmarks)
                assert mine.blendshapes == theirs.blendshapes


def test_the_gil_is_released_while_a_frame_is_tracked(model, tracker_path):
    """A Python thread keeps running while track() searches a faceless frame for a face (tens of ms)."""
    tracker = gombf.FaceTracker(model, tracker_path)
    counter = 0
    stop = threading.Event()

    def spin():
        nonlocal counter
        while not stop.is_set():
            counter += 1

    spinner = threading.Thread(target=spin)
    spinner.start()
    try:
        time.sleep(0.05)
        frame = np.random.default_rng(1).integers(0, 256, (480, 640, 3), dtype=np.uint8)
        before = counter
        start = time.perf_counter()
        tracker.track(frame, 0.0)
        elapsed = time.perf_counter() - start
        during = counter - before
    finally:
        stop.set()
        spinner.join()
    assert elapsed > 0.005
    # With the GIL held for the whole call the spinner could not have counted at all.
    assert during > 1000, f"{during} increments in {elapsed * 1000:.0f} ms"


def test_options_reach_the_tracker(model, tracker_path):
    tracker = gombf.FaceTracker(model, tracker_path, starts=5, confidence_threshold=0.25, threads=1,
                                velocity_damping=np.float64(0.5), redetect_interval=np.int64(3),
                                spread_starts_over_pose=True, focal_length_px=800, principal_point_px=(180, 144))
    options = tracker.options
    assert options["starts"] == 5 and options["confidence_threshold"] == 0.25
    assert options["velocity_damping"] == 0.5 and options["redetect_interval"] == 3
    assert options["spread_starts_over_pose"] is True and options["smooth"] is False
    assert tracker.stages == 2 and tracker.pixel_origin in (0.0, 1.0)
    assert tracker.model is model and tracker.tracker_path == tracker_path
    # The per-person landmark calibration: on by default, its fields by name.
    assert options["calibration_frames"] == 10 and options["calibration_weight"] == 0.4
    calibrated = gombf.FaceTracker(model, tracker_path, calibration_frames=0, calibration_weight=0.25,
                                   calibration_max_disagreement=0.1).options
    assert calibrated["calibration_frames"] == 0 and calibrated["calibration_weight"] == 0.25
    assert calibrated["calibration_max_disagreement"] == 0.1
    with pytest.raises(ValueError, match=r"--calibration-weight must be in \[0, 1\] \(got 2\)"):
        gombf.FaceTracker(model, tracker_path, calibration_weight=2.0)
    # The mirrored second track: off by default, its fields by name.
    assert options["mirror_track"] is False and options["mirror_starts"] == 0
    mirrored = gombf.FaceTracker(model, tracker_path, mirror_track=True, mirror_starts=3,
                                 mirror_max_disagreement=0.05).options
    assert mirrored["mirror_track"] is True and mirrored["mirror_starts"] == 3
    assert mirrored["mirror_max_disagreement"] == 0.05
    with pytest.raises(ValueError, match=r"--mirror-starts must be in \[0, 1000\]"):
        gombf.FaceTracker(model, tracker_path, mirror_track=True, mirror_starts=-1)


def test_bad_options_raise_with_the_librarys_message(model, tracker_path):
    with pytest.raises(TypeError, match=r"unknown option 'start'.*starts"):
        gombf.FaceTracker(model, tracker_path, start=3)
    with pytest.raises(ValueError, match=r"starts must be in \[1, 1000\] \(got 0\)"):
        gombf.FaceTracker(model, tracker_path, starts=0)
    with pytest.raises(ValueError, match=r"velocity damping must be in \[0, 1\] \(got 2\)"):
        gombf.FaceTracker(model, tracker_path, velocity_damping=2.0)
    with pytest.raises(ValueError, match="confidence threshold"):
        gombf.FaceTracker(model, tracker_path, confidence_threshold=math.nan)
    with pytest.raises(TypeError, match="option starts must be an int, not str"):
        gombf.FaceTracker(model, tracker_path, starts="20")
    with pytest.raises(TypeError, match="option starts must be an int, not bool"):
        gombf.FaceTracker(model, tracker_path, starts=True)
    with pytest.raises(TypeError, match="spread_starts_over_pose must be True or False"):
        gombf.FaceTracker(model, tracker_path, spread_starts_over_pose=1)
    with pytest.raises(ValueError, match="focal"):
        gombf.FaceTracker(model, tracker_path, focal_length_px=-5)
    with pytest.raises(ValueError, match="leave out focal_length_px"):
        gombf.FaceTracker(model, tracker_path, calibration_file="camera.yml", focal_length_px=800)
    with pytest.raises(ValueError, match="no-such-calibration.yml"):
        gombf.FaceTracker(model, tracker_path, calibration_file="no-such-calibration.yml")


def test_missing_or_wrong_files_raise_naming_the_file(model, tracker_path, tmp_path):
    missing = tmp_path / "missing.gfm"
    with pytest.raises(gombf.Error, match="missing.gfm"):
        gombf.FaceModel(missing)
    assert issubclass(gombf.Error, RuntimeError)
    with pytest.raises(RuntimeError, match="missing.gmbf"):
        gombf.FaceTracker(model, tmp_path / "missing.gmbf")
    not_a_tracker = tmp_path / "not-a-tracker.gmbf"
    not_a_tracker.write_bytes(b"GOMBFTRK" + bytes(40))
    with pytest.raises(RuntimeError, match="not-a-tracker.gmbf"):
        gombf.FaceTracker(model, not_a_tracker)
    with pytest.raises(RuntimeError, match="shape-predictor.dat"):
        gombf.FaceTracker(model, tracker_path, shape_predictor=tmp_path / "shape-predictor.dat")
    with pytest.raises(gombf.Error, match="no-such-video.mp4"):
        gombf.FrameSource(tmp_path / "no-such-video.mp4")
    with pytest.raises(TypeError, match="FaceModel"):
        gombf.FaceTracker("face.gfm", tmp_path / "t.gmbf")


def test_bad_images_raise_with_a_clear_message(shared_tracker):
    track = shared_tracker.track
    with pytest.raises(ValueError, match="dtype uint8, not float64"):
        track(np.zeros((240, 320, 3)), 0.0)
    with pytest.raises(ValueError, match=r"H×W×3 \(BGR\) or H×W \(grey\), not of shape \(240, 320, 4\)"):
        track(np.zeros((240, 320, 4), np.uint8), 0.0)
    with pytest.raises(ValueError, match=r"not of shape \(240,\)"):
        track(np.zeros(240, np.uint8), 0.0)
    with pytest.raises(ValueError, match="empty"):
        track(np.zeros((0, 320, 3), np.uint8), 0.0)
    with pytest.raises(ValueError, match="ascontiguousarray"):
        track(np.zeros((240, 640, 3), np.uint8)[:, ::2], 0.0)
    with pytest.raises(ValueError, match="ascontiguousarray"):
        track(np.zeros((320, 240), np.uint8).T, 0.0)
    with pytest.raises(TypeError, match="numpy.ndarray"):
        track([[0, 0], [0, 0]], 0.0)
    with pytest.raises(ValueError, match="timestamp_ms must be finite"):
        track(np.zeros((240, 320, 3), np.uint8), math.inf)
    track(np.zeros((240, 320, 3), np.uint8), 0.0)
    with pytest.raises(ValueError, match="is 160×120, the video started at 320×240"):
        track(np.zeros((120, 160, 3), np.uint8), 40.0)
    with pytest.raises(TypeError):
        track(np.zeros((240, 320, 3), np.uint8), "now")


def test_smoothed_results(model, tracker_path, video_frames):
    """smooth=True: the One Euro filter (tracking/output_smoothing.h); the first frame of a track passes through."""
    raw_tracker = gombf.FaceTracker(model, tracker_path)
    smooth_tracker = gombf.FaceTracker(model, tracker_path, smooth=True)
    assert smooth_tracker.options["smooth"] is True
    raw = [raw_tracker.track(image, t) for image, t in video_frames]
    smooth = [smooth_tracker.track(image, t) for image, t in video_frames]
    assert [r.success for r in raw] == [s.success for s in smooth]
    np.testing.assert_array_equal(raw[0].landmarks, smooth[0].landmarks)
    later = [(r, s) for r, s in zip(raw[1:], smooth[1:]) if r.success]
    assert later and any(not np.array_equal(r.landmarks, s.landmarks) for r, s in later)
    with pytest.raises(ValueError, match="timestamp"):
        smooth_tracker.track(video_frames[0][0], 0.0)  # back in time


def test_smoothing_parameters_per_group(model, tracker_path):
    """smooth={group: {parameter: value}} changes those groups and keeps the defaults of the rest."""
    tracker = gombf.FaceTracker(model, tracker_path, smooth={"face_motion": {"beta": 8, "predict": False},
                                                              "landmarks": {"min_cutoff_hz": 1.5}})
    smoothing = tracker.options["smoothing"]
    assert tracker.options["smooth"] is True
    assert smoothing["face_motion"]["beta"] == 8 and smoothing["face_motion"]["predict"] is False
    assert smoothing["face_motion"]["d_cutoff_hz"] == 16  # the default, kept
    assert smoothing["landmarks"]["min_cutoff_hz"] == 1.5
    assert gombf.FaceTracker(model, tracker_path).options["smoothing"] is None
    with pytest.raises(TypeError, match=r"smooth: unknown group 'eyes'"):
        gombf.FaceTracker(model, tracker_path, smooth={"eyes": {"beta": 1}})
    with pytest.raises(TypeError, match=r"smooth\['landmarks'\]: unknown parameter 'cutoff'"):
        gombf.FaceTracker(model, tracker_path, smooth={"landmarks": {"cutoff": 1}})
    with pytest.raises(TypeError, match=r"smooth\['rotation'\]\['beta'\] must be a number"):
        gombf.FaceTracker(model, tracker_path, smooth={"rotation": {"beta": "fast"}})
    with pytest.raises(ValueError, match=r"smoothing: translation min_cutoff 0 Hz is not in \(0, 1000\]"):
        gombf.FaceTracker(model, tracker_path, smooth={"translation": {"min_cutoff_hz": 0}})
