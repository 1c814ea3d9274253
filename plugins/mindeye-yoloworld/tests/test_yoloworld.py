"""yolo-world: the offline message, and the real integration path on a real photograph.

No weights exist on this machine and nothing may be downloaded, so the model is built from
ultralytics' own architecture file (yolov8s-worldv2.yaml, random weights) and given text
embeddings of the right shape directly, bypassing CLIP. Its boxes mean nothing; what is
tested is everything around them: preprocessing of a real RGB frame, ultralytics' decoding
and NMS, the mapping of class indices back to vocabulary words, the pixel frame of the boxes,
and ultralytics' tracker.
"""

import importlib.util
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from mindeye_kit.detection import FrameError, ModelFilesMissing, VocabularyError
from mindeye_kit.plugins import PluginHost
from mindeye_kit.types import SceneFrame

torch = pytest.importorskip("torch")
skimage_data = pytest.importorskip("skimage.data")

VOCAB = ["cup", "bowl", "spoon"]


@pytest.fixture(scope="module")
def coffee_frame():
    image = skimage_data.coffee()  # a real photograph, shipped inside the scikit-image wheel
    return SceneFrame(t_ns=1_000_000_000, width=image.shape[1], height=image.shape[0], image=image)


@pytest.fixture(scope="module")
def detector():
    from mindeye_yoloworld.detector import UntrainedModelWarning, YoloWorldDetector

    torch.set_num_threads(1)
    torch.manual_seed(0)
    det = YoloWorldDetector(weights="yolov8s-worldv2.yaml", imgsz=160, conf=0.3)
    with pytest.warns(UntrainedModelWarning):
        model = det.model
    # Random weights score every box near sigmoid(-10); zero the contrastive heads' bias so
    # boxes cross `conf` and the decoding path really has something to decode.
    for head in model.model.model[-1].cv4:
        head.bias.data.fill_(0.0)
    return det


@pytest.fixture(scope="module")
def embeddings():
    gen = torch.Generator().manual_seed(1)
    return torch.randn(len(VOCAB), 512, generator=gen)


def _box_set(detections):
    return sorted((d.label, tuple(round(v, 1) for v in d.box)) for d in detections)


def test_offline_without_weights_one_message_names_every_file(tmp_path):
    host = PluginHost()
    with pytest.raises(ModelFilesMissing) as info:
        host.create("detector", "yolo-world", {"weights": "yolov8s-worldv2.pt"})
    message = str(info.value)
    assert "\n" not in message
    for needed in ("yolov8s-worldv2.pt", "ViT-B-32.pt", "weights =", "clip", "offline", "ssd-coco"):
        assert needed in message, needed
    factory = host.get("detector", "yolo-world").factory
    assert factory.doctor(weights="yolov8s-worldv2.pt") == [message]


def test_a_path_that_does_not_exist_is_named(tmp_path):
    from mindeye_yoloworld.detector import YoloWorldDetector

    missing = tmp_path / "weights" / "my-world.pt"
    with pytest.raises(ModelFilesMissing, match="my-world.pt"):
        YoloWorldDetector(weights=str(missing))


def test_plugin_import_is_light():
    code = ("import sys, mindeye_yoloworld; "
            "bad = [m for m in ('torch', 'ultralytics', 'cv2') if m in sys.modules]; "
            "sys.exit(repr(bad) if bad else 0)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr


def test_raw_output_becomes_detections_with_vocabulary_labels(detector, embeddings, coffee_frame):
    detector.set_text_embeddings(VOCAB, embeddings)
    detections = detector.detect(coffee_frame, VOCAB)
    assert detections, "the lifted heads must give boxes to decode"
    # The same model call, decoded independently: class index -> vocabulary word, boxes in
    # the ORIGINAL image's pixels (the network saw a 160 px letterboxed copy).
    image_bgr = np.ascontiguousarray(coffee_frame.image[:, :, ::-1])
    raw = detector.model.predict(image_bgr, imgsz=160, conf=0.3, verbose=False, device="cpu")[0]
    assert raw.orig_shape == (400, 600)
    expected = sorted((VOCAB[int(c)], tuple(round(float(v), 1) for v in b))
                      for b, c in zip(raw.boxes.xyxy, raw.boxes.cls))
    assert _box_set(detections) == expected
    for det in detections:
        assert det.label in VOCAB
        x0, y0, x1, y1 = det.box
        assert 0 <= x0 < x1 <= 600 and 0 <= y0 < y1 <= 400
        assert 0.3 <= det.score <= 1.0
    # Boxes spread over the whole 600 x 400 frame, not the 160 px network input.
    assert max(d.box[2] for d in detections) > 200


def test_labels_follow_their_embeddings_when_the_vocabulary_is_reordered(detector, embeddings,
                                                                           coffee_frame):
    detector.set_text_embeddings(VOCAB, embeddings)
    first = detector.detect(coffee_frame, VOCAB)
    order = [2, 0, 1]
    detector.set_text_embeddings([VOCAB[i] for i in order], embeddings[order])
    reordered = detector.detect(coffee_frame, [VOCAB[i] for i in order])
    assert first and _box_set(first) == _box_set(reordered)


def test_a_new_vocabulary_needs_clip_and_says_so(detector, coffee_frame):
    with pytest.raises(ModelFilesMissing, match="ViT-B-32.pt"):
        detector.detect(coffee_frame, ["kettle", "watering can"])


def test_empty_vocabulary_and_bad_frames_are_clear_errors(detector, coffee_frame):
    with pytest.raises(VocabularyError, match="vocabulary is empty"):
        detector.detect(coffee_frame, [])
    with pytest.raises(VocabularyError):
        detector.detect(coffee_frame, ["  ", ""])
    grey = SceneFrame(0, 600, 400, coffee_frame.image[:, :, 0])
    with pytest.raises(FrameError, match=r"\(400, 600\)"):
        detector.detect(grey, VOCAB)
    wrong_size = SceneFrame(0, 640, 480, coffee_frame.image)
    with pytest.raises(FrameError, match="640x480"):
        detector.detect(wrong_size, VOCAB)


def test_ultralytics_tracker_keeps_ids_across_frames(detector, embeddings, coffee_frame):
    detector.set_text_embeddings(VOCAB, embeddings)
    image = coffee_frame.image
    ids_per_frame = []
    for k in range(4):
        shifted = np.ascontiguousarray(np.roll(image, 2 * k, axis=1))  # the camera pans 2 px/frame
        frame = SceneFrame(1_000_000_000 + k * 33_333_333, 600, 400, shifted)
        objects = detector.track(frame, VOCAB)
        assert all(o.label in VOCAB and o.t_ns == frame.t_ns for o in objects)
        ids_per_frame.append({o.object_id for o in objects})
    assert ids_per_frame[-1], "tracks must be confirmed after a few frames"
    # The same objects keep their ids from frame to frame.
    assert len(ids_per_frame[-1] & ids_per_frame[-2]) >= 0.8 * len(ids_per_frame[-1])


def test_saved_weights_with_their_classes_need_no_clip(detector, embeddings, coffee_frame, tmp_path):
    """A .pt saved after setting classes (as the stock weights carry COCO's names) serves any
    subset of those names without CLIP, by class selection."""
    from mindeye_yoloworld.detector import YoloWorldDetector

    detector.set_text_embeddings(VOCAB, embeddings)
    detector.model.save(tmp_path / "world-cup-bowl-spoon.pt")
    saved = YoloWorldDetector(weights=str(tmp_path / "world-cup-bowl-spoon.pt"), imgsz=160, conf=0.3)
    assert saved.baked_classes() == VOCAB
    both = saved.detect(coffee_frame, ["spoon", "cup"])
    assert both and {d.label for d in both} <= {"spoon", "cup"}
    spoon_only = saved.detect(coffee_frame, ["spoon"])
    assert spoon_only
    assert _box_set(spoon_only) == _box_set([d for d in both if d.label == "spoon"])
    with pytest.raises(ModelFilesMissing, match="CLIP"):
        saved.detect(coffee_frame, ["spoon", "kettle"])


def test_a_new_vocabulary_restarts_ultralytics_tracker_without_reusing_ids(detector, embeddings,
                                                                          coffee_frame):
    detector.set_text_embeddings(VOCAB, embeddings)
    frames = [SceneFrame(5_000_000_000 + k * 33_333_333, 600, 400, coffee_frame.image)
              for k in range(6)]
    before = set()
    for frame in frames[:3]:
        before = {o.object_id for o in detector.track(frame, VOCAB)}
    assert before
    detector.set_text_embeddings(VOCAB[:2], embeddings[:2])
    after = set()
    for frame in frames[3:]:
        after |= {o.object_id for o in detector.track(frame, VOCAB[:2])}
    assert after and min(after) > max(before)


# --- export: the vocabulary baked into an ONNX / OpenVINO model, cached ----------------------


@pytest.fixture(scope="module")
def saved_weights(detector, embeddings, tmp_path_factory):
    """The architecture's (random) weights as a .pt file, as a user's weights would be."""
    path = tmp_path_factory.mktemp("weights") / "world.pt"
    detector.set_text_embeddings(VOCAB, embeddings)
    detector.model.save(path)
    return path


def _square(frame):
    """A square crop: the exported model's fixed input and PyTorch's then letterbox alike."""
    image = np.ascontiguousarray(frame.image[:, 100:500])
    return SceneFrame(frame.t_ns, 400, 400, image)


def _exporting(weights, fmt, cache, words, emb, **options):
    from mindeye_yoloworld.detector import YoloWorldDetector

    det = YoloWorldDetector(weights=str(weights), imgsz=160, conf=0.3, export=fmt,
                            export_dir=str(cache), **options)
    det.set_text_embeddings(words, emb)
    return det


def _built_and_detecting(det, frame, cache, name):
    """A first detection with a new export: built now into `cache`, boxes of the vocabulary
    inside the 400 x 400 frame; (detections, the export's path)."""
    found = det.detect(frame, VOCAB)
    path, built = det.last_export
    assert built and path.endswith(name) and path.startswith(str(cache))
    assert found and {d.label for d in found} <= set(VOCAB)
    assert all(0 <= d.box[0] < d.box[2] <= 400 and 0 <= d.box[1] < d.box[3] <= 400 for d in found)
    return found, path


@pytest.mark.slow
def test_onnx_export_bakes_the_vocabulary_in_and_is_rebuilt_only_when_it_changes(
        saved_weights, embeddings, coffee_frame, tmp_path):
    onnxruntime = pytest.importorskip("onnxruntime")
    cache = tmp_path / "exports"
    det = _exporting(saved_weights, "onnx", cache, VOCAB, embeddings)
    frame = _square(coffee_frame)
    found, path = _built_and_detecting(det, frame, cache, "model.onnx")
    # The exported graph computes what the PyTorch model with these embeddings computes.
    x = torch.rand(1, 3, 160, 160, generator=torch.Generator().manual_seed(2))
    with torch.no_grad():
        expected = det.model.model.eval()(x)[0].numpy()
    session = onnxruntime.InferenceSession(path, providers=["CPUExecutionProvider"])
    got = session.run(None, {session.get_inputs()[0].name: x.numpy()})[0]
    assert got.shape == expected.shape == (1, 4 + len(VOCAB), 525)
    np.testing.assert_allclose(got, expected, rtol=1e-3, atol=1e-3)
    # Same weights and words in a new session: the cached file, not a new export.
    again = _exporting(saved_weights, "onnx", cache, VOCAB, embeddings)
    assert _box_set(again.detect(frame, VOCAB)) == _box_set(found)
    assert again.last_export == (path, False)
    # A new vocabulary: a new export, beside the old one.
    fewer = _exporting(saved_weights, "onnx", cache, VOCAB[:2], embeddings[:2])
    assert {d.label for d in fewer.detect(frame, VOCAB[:2])} <= set(VOCAB[:2])
    new_path, built = fewer.last_export
    assert built and new_path != path
    assert len(list(cache.iterdir())) == 2


@pytest.mark.slow
def test_openvino_export_detects_with_the_vocabulary(saved_weights, embeddings, coffee_frame,
                                                      tmp_path):
    pytest.importorskip("openvino")
    det = _exporting(saved_weights, "openvino", tmp_path, VOCAB, embeddings)
    torch_boxes = _exporting(saved_weights, "none", tmp_path, VOCAB, embeddings)
    frame = _square(coffee_frame)
    found = det.detect(frame, VOCAB)
    assert det.last_export[0].endswith("model_openvino_model") and det.last_export[1]
    assert found and {d.label for d in found} <= set(VOCAB)
    assert len(found) == pytest.approx(len(torch_boxes.detect(frame, VOCAB)), rel=0.2)


@pytest.mark.slow
def test_openvino_int8_export_is_quantized_on_the_users_frames_and_cached(
        saved_weights, embeddings, coffee_frame, tmp_path):
    ov = pytest.importorskip("openvino")
    pytest.importorskip("nncf")
    import cv2

    from mindeye_yoloworld.calibration import network_input

    frames = tmp_path / "calibration"  # the user's own frames: the photograph, panning
    frames.mkdir()
    for k in range(3):
        cv2.imwrite(str(frames / f"{k}.png"), np.roll(coffee_frame.image[:, :, ::-1], 30 * k, 1))
    cache = tmp_path / "exports"
    int8 = dict(calibration=str(frames), calibration_frames=3)
    det = _exporting(saved_weights, "openvino-int8", cache, VOCAB, embeddings, **int8)
    frame = _square(coffee_frame)
    found, path = _built_and_detecting(det, frame, cache, "model_int8_openvino_model")
    # Really 8-bit: a quantizer before the convolutions (the box decoding excepted).
    core = ov.Core()
    model = core.read_model(next(Path(path).glob("*.xml")))
    kinds = [op.get_type_name() for op in model.get_ops()]
    assert kinds.count("FakeQuantize") >= 0.9 * (kinds.count("Convolution") - 1)
    # Calibrated on the frames as the network sees them: the quantizer on the input image
    # spans 0-1 (pixels / 255), as the calibration frames do.
    image_range = [_constant(fq.input_value(i)) for fq in model.get_ops()
                   if fq.get_type_name() == "FakeQuantize" and _feeds_on_input(fq)
                   for i in (1, 2)]
    assert image_range and -0.01 <= min(image_range) <= 0.05 and 0.8 <= max(image_range) <= 1.01
    # It was quantized from the float export of the same words, which stays cached beside it,
    # and its boxes are that model's to a fraction of a pixel: the box decoding stayed in
    # floating point (8 bits over a 160 px range would round them by up to 0.6 px).
    float_det = _exporting(saved_weights, "openvino", cache, VOCAB, embeddings)
    float_det.detect(frame, VOCAB)
    float_path, float_built = float_det.last_export
    assert not float_built
    x = network_input(coffee_frame.image, 160)
    f32, i8 = (core.compile_model(core.read_model(next(Path(p).glob("*.xml"))), "CPU")(x)[0]
               for p in (float_path, path))
    assert f32.shape == i8.shape == (1, 4 + len(VOCAB), 525)
    np.testing.assert_allclose(i8[0, :4], f32[0, :4], atol=0.05)
    # Same calibration in a new session: the cached file, not a new quantization.
    again = _exporting(saved_weights, "openvino-int8", cache, VOCAB, embeddings, **int8)
    assert _box_set(again.detect(frame, VOCAB)) == _box_set(found)
    assert again.last_export == (path, False)


def _constant(output):
    return float(np.asarray(output.get_node().get_data()).ravel()[0])


def _feeds_on_input(node):
    """Whether the node reads the model's input image (through type conversions only)."""
    source = node.input_value(0).get_node()
    while source.get_type_name() == "Convert":
        source = source.input_value(0).get_node()
    return source.get_type_name() == "Parameter"


def test_an_export_key_changes_with_weights_words_embeddings_and_size(saved_weights, tmp_path):
    from mindeye_yoloworld import export

    base = dict(weights=export.file_digest(saved_weights), words=VOCAB, embeddings="e1",
                imgsz=160, fmt="onnx")
    other = tmp_path / "other.pt"
    other.write_bytes(saved_weights.read_bytes() + b"\0")  # any change to the file
    assert export.file_digest(other) != base["weights"]
    key = export.export_key(**base)
    assert key == export.export_key(**base)
    for change in (dict(weights=export.file_digest(other)), dict(words=VOCAB[::-1]),
                   dict(embeddings="e2"), dict(imgsz=320), dict(fmt="openvino")):
        assert export.export_key(**{**base, **change}) != key, change
    if importlib.util.find_spec("nncf"):  # int8: the calibration files and frame count too
        int8 = {**base, "fmt": "openvino-int8"}
        assert export.export_key(**int8, calibration="files-1\n300") != export.export_key(
            **int8, calibration="files-2\n300") != export.export_key(**int8)


def test_an_unknown_export_format_is_refused_by_the_options():
    from mindeye_yoloworld.detector import YoloWorldDetector

    with pytest.raises(Exception, match="export"):
        YoloWorldDetector.Options(export="tensorrt")
