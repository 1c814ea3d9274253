"""YOLO-World exported with its vocabulary baked in (ONNX Runtime or OpenVINO), cached.

Ultralytics' own deployment path for YOLO-World: set the classes (the text embeddings become
constants of the graph), then `export`. The exported model runs without PyTorch's overhead
and without CLIP, several times faster on a CPU, but it knows only the words it was exported
with. So an export is cached under a key made of everything that decides it: the weights
(a hash of the file, or of the parameters for an architecture-only .yaml, which are random
each time), the words, the text embeddings where they were injected, the input size, the
format and the ultralytics version. A new vocabulary or new weights gives a new key, and a
new export (seconds to a minute on a CPU, once); the same ones reuse the file.

`openvino-int8` goes one step further: the OpenVINO export is quantized after training with
NNCF (`nncf.quantize`, 8-bit weights and activations, the box-decoding head kept in floating
point as ultralytics' own int8 export keeps it), calibrated on frames the user supplies
(calibration.py). Its key adds the calibration files' identity and the number of frames.

Exports are written into a temporary folder in the cache and renamed into place, so two
sessions exporting at once never see half a file.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

FORMATS = ("onnx", "openvino")  # what ultralytics exports; "openvino-int8" builds on "openvino"
INT8 = "openvino-int8"
_UNSET = object()


def default_cache_dir() -> Path:
    """`<ultralytics weights_dir>/mindeye-exports` (beside the weights it is made from)."""
    from .files import ultralytics_weights_dir

    return ultralytics_weights_dir() / "mindeye-exports"


def file_digest(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def parameters_digest(module) -> str:
    """A hash of a torch module's parameters and buffers (an untrained model's random ones)."""
    digest = hashlib.sha256()
    for name, tensor in sorted(module.state_dict().items()):
        digest.update(name.encode())
        digest.update(tensor.detach().cpu().contiguous().numpy().tobytes())
    return digest.hexdigest()


def export_key(*, weights: str, words: Sequence[str], embeddings: str, imgsz: int,
               fmt: str, calibration: str = "") -> str:
    """The cache key of one export: 24 hex digits of a hash over what decides it."""
    import ultralytics

    parts = [weights, "\n".join(words), embeddings, str(imgsz), fmt, ultralytics.__version__]
    if calibration:  # only int8 exports have one; the others keep their earlier keys
        from importlib.metadata import version  # not `import nncf`: seconds, for a key

        parts += [calibration, version("nncf")]
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()[:24]


def exported_path(cache_dir: Path, key: str, fmt: str) -> Path:
    # ultralytics tells an OpenVINO model by its folder's "_openvino_model" ending.
    name = {"onnx": "model.onnx", INT8: "model_int8_openvino_model"}.get(fmt, "model_openvino_model")
    return cache_dir / key / name


def export(yolo, *, fmt: str, imgsz: int, key: str, cache_dir: Path) -> tuple[Path, bool]:
    """(the exported model for `key`, whether it was built now). `yolo` is the ultralytics
    model with its classes already set."""
    if fmt not in FORMATS:
        raise ValueError(f"export format must be one of {FORMATS}, not {fmt!r}")

    def build(work: Path) -> Path:
        inner = yolo.model
        had = inner.__dict__.get("pt_path", _UNSET)
        try:
            inner.pt_path = str(work / "model.pt")  # where ultralytics writes the export
            return Path(yolo.export(format=fmt, imgsz=imgsz, device="cpu", verbose=False))
        finally:
            if had is _UNSET:
                inner.__dict__.pop("pt_path", None)
            else:
                inner.pt_path = had

    return _cached(exported_path(cache_dir, key, fmt), build)


def quantized(fp32: Path, *, key: str, cache_dir: Path,
              calibration_inputs: Callable[[], Sequence[np.ndarray]]) -> tuple[Path, bool]:
    """(the int8 model for `key`, whether it was built now), quantized from the OpenVINO
    export `fp32` with the network inputs `calibration_inputs()` returns (1 x 3 x H x W
    float32 in 0-1, letterboxed as the predictor does); called only when building."""

    def build(work: Path) -> Path:
        import nncf
        import openvino as ov

        model = ov.Core().read_model(next(fp32.glob("*.xml")))
        inputs = list(calibration_inputs())
        int8 = nncf.quantize(model, nncf.Dataset(inputs), subset_size=len(inputs),
                             preset=nncf.QuantizationPreset.MIXED,
                             ignored_scope=_box_decoding(model, nncf))
        out = work / exported_path(cache_dir, key, INT8).name
        out.mkdir()
        ov.save_model(int8, out / "model.xml", compress_to_fp16=False)
        shutil.copy2(fp32 / "metadata.yaml", out / "metadata.yaml")  # names, imgsz, task
        return out

    return _cached(exported_path(cache_dir, key, INT8), build)


def _box_decoding(model, nncf):
    """What stays in floating point: the head's own decoding (the distribution-focal box
    integral, anchors and strides, the concatenated output) and every Sigmoid, whose outputs
    are pixel coordinates and scores that 8 bits would round; the head's convolutions are
    quantized like the rest. (ultralytics' own int8 export draws the same line.) The head is
    the module of the graph's last Sigmoid, the scores'."""
    ops = model.get_ordered_ops()
    sigmoids = [op.get_friendly_name() for op in ops if op.get_type_name() == "Sigmoid"]
    if not sigmoids:
        return None
    head = sigmoids[-1].split("/", 1)[0]  # e.g. "__module.model.22"
    keep = [op.get_friendly_name() for op in ops
            if op.get_type_name() == "Sigmoid"
            or op.get_friendly_name().startswith((f"{head}/", f"{head}.dfl"))]
    return nncf.IgnoredScope(names=keep)


def _cached(target: Path, build: Callable[[Path], Path]) -> tuple[Path, bool]:
    """`target` if it exists, else what `build(work_folder)` makes, renamed into place."""
    if target.exists():
        return target, False
    target.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=".export-", dir=target.parent))
    try:
        produced = build(work)
        try:
            os.replace(produced, target)
        except OSError:
            if not target.exists():  # another process won the race: theirs is as good
                raise
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return target, True
