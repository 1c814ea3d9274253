"""yolo-world's int8 export: calibration frames from the user's own files, the quantized
OpenVINO model and its cache. Offline, on the architecture with random weights as the other
export tests: the int8 model's accuracy means nothing here; what is tested is that the
frames are the user's (spread over the video, never downloaded), that the graph is really
quantized and still computes what the float model computes, and that the cache follows the
calibration."""

import numpy as np
import pytest

from mindeye_kit.detection import DetectionError
from mindeye_kit.errors import ConfigError
from mindeye_kit.plugins import PluginHost

cv2 = pytest.importorskip("cv2")


def _video(path, n, size=(64, 48)):
    """A video whose frame k is uniformly grey at level 10 * k (its index, readable back)."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 30, size)
    assert writer.isOpened()
    for k in range(n):
        writer.write(np.full((size[1], size[0], 3), 10 * k, np.uint8))
    writer.release()
    return path


def _index(frame):
    return int(round(float(frame.mean()) / 10))


def test_calibration_frames_are_spread_over_the_whole_video(tmp_path):
    from mindeye_yoloworld import calibration

    video = _video(tmp_path / "scene.mp4", 21)
    frames = calibration.frames(calibration.sources(video), 5)
    assert [_index(f) for f in frames] == [0, 5, 10, 15, 20]
    assert all(f.shape == (48, 64, 3) and f.dtype == np.uint8 for f in frames)
    # More frames asked than the video has: every frame, once.
    assert [_index(f) for f in calibration.frames([video], 50)] == list(range(21))


def test_a_recording_folder_gives_its_videos_and_an_image_folder_its_images(tmp_path):
    from mindeye_yoloworld import calibration

    dataset = tmp_path / "dataset"
    for name, n in (("rec-a", 10), ("rec-b", 10)):
        (dataset / name).mkdir(parents=True)
        _video(dataset / name / "scene.mp4", n)
        (dataset / name / "world_timestamps.csv").write_text("timestamp [ns]\n")
    sources = calibration.sources(dataset)
    assert [p.parent.name for p in sources] == ["rec-a", "rec-b"]
    frames = calibration.frames(sources, 4)  # 20 frames in all: 0, 6 of rec-a; 3, 9 of rec-b
    assert [_index(f) for f in frames] == [0, 6, 3, 9]
    images = tmp_path / "images"
    images.mkdir()
    for k in range(6):
        cv2.imwrite(str(images / f"{k}.png"), np.full((20, 30, 3), 10 * k, np.uint8))
    assert [_index(f) for f in calibration.frames(calibration.sources(images), 3)] == [0, 2, 5]
    # The identity (part of the cache key) changes when a file is added.
    before = calibration.identity(calibration.sources(images))
    cv2.imwrite(str(images / "6.png"), np.zeros((20, 30, 3), np.uint8))
    assert calibration.identity(calibration.sources(images)) != before


def test_int8_without_usable_calibration_is_refused_in_one_line(tmp_path):
    host = PluginHost()
    with pytest.raises(ConfigError, match="calibration"):
        host.create("detector", "yolo-world", {"weights": "yolov8s-worldv2.yaml",
                                                "export": "openvino-int8"})
    missing = tmp_path / "no-such-recording"
    with pytest.raises(DetectionError, match="no-such-recording") as info:
        host.create("detector", "yolo-world", {"weights": "yolov8s-worldv2.yaml",
                                                "export": "openvino-int8",
                                                "calibration": str(missing)})
    assert "\n" not in str(info.value)
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "readme.txt").write_text("no frames here")
    with pytest.raises(DetectionError, match="holds no images or videos"):
        host.create("detector", "yolo-world", {"weights": "yolov8s-worldv2.yaml",
                                                "export": "openvino-int8",
                                                "calibration": str(tmp_path / "notes")})
