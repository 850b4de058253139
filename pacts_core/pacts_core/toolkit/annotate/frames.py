"""Camera frames for the page as JPEG sprite sheets: a grid of frames per image, so the browser
steps frames by drawing part of an image it already has, with one request per sheet."""

from __future__ import annotations

import io
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from PIL import Image

from pacts_core.data.lerobot import LeRobotDataset

SHEET_PIXELS = 2048  # sheets at most this wide and high: every browser decodes them
FRAMES_PER_SHEET = 100  # the first sheet decodes in ~0.1 s, so the first frame shows at once
MAX_FRAME_WIDTH = 480  # wider frames are scaled down for display
JPEG_QUALITY = 85
CACHED_SHEETS = 64


@dataclass(frozen=True)
class SheetLayout:
    width: int  # of one frame, as shown
    height: int
    columns: int
    rows: int
    frames: int  # in the episode

    @property
    def per_sheet(self) -> int:
        return self.columns * self.rows

    @property
    def sheets(self) -> int:
        return -(-self.frames // self.per_sheet)

    def as_dict(self) -> dict:
        return {
            "width": self.width,
            "height": self.height,
            "columns": self.columns,
            "rows": self.rows,
            "per_sheet": self.per_sheet,
            "sheets": self.sheets,
        }


def sheet_layout(frame_shape: list[int], frames: int) -> SheetLayout:
    height, width = int(frame_shape[0]), int(frame_shape[1])
    if width > MAX_FRAME_WIDTH:
        height, width = max(1, round(height * MAX_FRAME_WIDTH / width)), MAX_FRAME_WIDTH
    columns = max(1, min(SHEET_PIXELS // width, 10))
    wanted = min(frames, FRAMES_PER_SHEET)
    rows = max(1, min(SHEET_PIXELS // height, -(-wanted // columns)))
    return SheetLayout(width, height, columns, rows, frames)


class FrameSheets:
    """Decodes sheets on request (only that sheet's frames) and keeps the recent ones."""

    def __init__(self, ds: LeRobotDataset) -> None:
        self.ds = ds
        self._cache: OrderedDict[tuple[int, str, int], bytes] = OrderedDict()
        self._lock = threading.Lock()

    def layout(self, episode: int, key: str) -> SheetLayout:
        self._check_key(key)
        length = int(self.ds.episodes["length"].iloc[episode])
        return sheet_layout(self.ds.features[key]["shape"], length)

    def sheet(self, episode: int, key: str, index: int) -> bytes:
        layout = self.layout(episode, key)
        if not 0 <= index < layout.sheets:
            raise IndexError(
                f"episode {episode} {key}: sheet {index} does not exist ({layout.sheets} sheets)"
            )
        with self._lock:
            cached = self._cache.get((episode, key, index))
            if cached is not None:
                self._cache.move_to_end((episode, key, index))
                return cached
        start = index * layout.per_sheet
        frames = self.ds.frames(episode, key, start, start + layout.per_sheet)
        data = _encode_sheet(frames, layout)
        with self._lock:
            self._cache[(episode, key, index)] = data
            while len(self._cache) > CACHED_SHEETS:
                self._cache.popitem(last=False)
        return data

    def _check_key(self, key: str) -> None:
        if key not in self.ds.video_keys:
            raise KeyError(f"{key!r} is not a video feature; the dataset has {self.ds.video_keys}")


def _encode_sheet(frames: np.ndarray, layout: SheetLayout) -> bytes:
    rows = -(-len(frames) // layout.columns)
    sheet = Image.new("RGB", (layout.columns * layout.width, rows * layout.height))
    for i, frame in enumerate(frames):
        image = Image.fromarray(frame)
        if image.size != (layout.width, layout.height):
            image = image.resize((layout.width, layout.height), Image.Resampling.BILINEAR)
        row, column = divmod(i, layout.columns)
        sheet.paste(image, (column * layout.width, row * layout.height))
    out = io.BytesIO()
    sheet.save(out, format="JPEG", quality=JPEG_QUALITY)
    return out.getvalue()
