"""Calibration frames for an int8 export: images the user already has, never a download.

Post-training int8 quantization measures the range of every activation on real inputs, so
it needs frames like the ones the detector will see. The source is the user's own: a scene
video (a recording's `*.mp4`), a recording folder or a dataset folder (every video below it),
or a folder of images. `count` frames are taken evenly spread over all of them, so a long
recording contributes its whole length rather than its first seconds.

`identity` names the chosen files by path, size and modification time: part of the export's
cache key, so new calibration material gives a new export without decoding anything to
find out.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from mindeye_kit.errors import DetectionError

from .files import NAME

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mkv", ".mov", ".webm")


def sources(path: str | Path) -> list[Path]:
    """The images, or else the videos, that `path` is or holds (sorted); a clear error when none."""
    where = Path(path).expanduser()
    if not where.exists():
        raise DetectionError(f"{NAME}: the calibration source {where} does not exist; set "
                             "[plugins.yolo-world] calibration to a scene video, a recording "
                             "folder or a folder of images.")
    if where.is_file():
        if where.suffix.lower() in IMAGE_SUFFIXES + VIDEO_SUFFIXES:
            return [where]
        raise DetectionError(f"{NAME}: the calibration source {where} is neither an image nor a "
                             f"video ({', '.join(IMAGE_SUFFIXES + VIDEO_SUFFIXES)}).")
    files = sorted(p for p in where.rglob("*") if p.is_file() and not p.name.startswith("."))
    images = [p for p in files if p.suffix.lower() in IMAGE_SUFFIXES]
    videos = [p for p in files if p.suffix.lower() in VIDEO_SUFFIXES]
    if images or videos:
        return images or videos
    raise DetectionError(f"{NAME}: the calibration folder {where} holds no images or videos; "
                         "point calibration at a recording's scene video, a recording folder "
                         "or a folder of images from your own camera.")


def identity(paths: list[Path]) -> str:
    """A hash of the files' paths, sizes and modification times."""
    digest = hashlib.sha256()
    for p in paths:
        stat = p.stat()
        digest.update(f"{p.resolve()}\0{stat.st_size}\0{stat.st_mtime_ns}\n".encode())
    return digest.hexdigest()


def frames(paths: list[Path], count: int) -> list[np.ndarray]:
    """`count` RGB frames (H x W x 3 uint8) spread evenly over the files (fewer if they hold
    fewer), in order."""
    import cv2

    if paths[0].suffix.lower() in IMAGE_SUFFIXES:
        chosen = [paths[i] for i in _spread(len(paths), count)]
        out = []
        for p in chosen:
            bgr = cv2.imread(str(p), cv2.IMREAD_COLOR)
            if bgr is None:
                raise DetectionError(f"{NAME}: the calibration image {p} cannot be read "
                                     "(corrupt or an unsupported format); remove or replace it.")
            out.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
        return out
    lengths = [_frame_count(p) for p in paths]
    wanted = set(_spread(sum(lengths), count))
    out, start = [], 0
    for p, n in zip(paths, lengths):
        out += _read_video(p, sorted(i - start for i in wanted if start <= i < start + n))
        start += n
    if not out:
        raise DetectionError(f"{NAME}: no frame of {', '.join(map(str, paths))} could be "
                             "decoded for calibration; convert the video to H.264 mp4.")
    return out


def _spread(total: int, count: int) -> list[int]:
    if total <= count:
        return list(range(total))
    return sorted({int(round(v)) for v in np.linspace(0, total - 1, count)})


def _frame_count(path: Path) -> int:
    import cv2

    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            raise DetectionError(f"{NAME}: the calibration video {path} cannot be decoded "
                                 "(corrupt, truncated or an unsupported codec).")
        return max(int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0), 0)
    finally:
        cap.release()


def _read_video(path: Path, indices: list[int]) -> list[np.ndarray]:
    """The frames at `indices` (sorted), decoding straight through (seeking is unreliable
    in many codecs); stops early at the real end of a video whose header overstates it."""
    import cv2

    out: list[np.ndarray] = []
    if not indices:
        return out
    cap = cv2.VideoCapture(str(path))
    try:
        index, wanted = 0, iter(indices)
        target = next(wanted)
        while target is not None:
            if index < target:
                if not cap.grab():
                    break
                index += 1
                continue
            ok, bgr = cap.read()
            if not ok or bgr is None:
                break
            out.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
            index += 1
            target = next(wanted, None)
    finally:
        cap.release()
    return out


def network_input(rgb: np.ndarray, imgsz: int) -> np.ndarray:
    """The frame as the exported model receives it from ultralytics' predictor: letterboxed
    to imgsz x imgsz (grey borders), 1 x 3 x H x W RGB float32 in 0-1."""
    from ultralytics.data.augment import LetterBox

    boxed = LetterBox(new_shape=(imgsz, imgsz), auto=False)(image=rgb)
    return np.ascontiguousarray(boxed.transpose(2, 0, 1)[None], dtype=np.float32) / 255.0
