"""Helpers shared by the viz tests."""

import numpy as np


def rgb(im) -> np.ndarray:
    """An image (PIL or array) as an (H, W, 3) int array."""
    return np.asarray(im.convert("RGB") if hasattr(im, "convert") else im)[..., :3].astype(int)


def near(px: np.ndarray, color: str, tol: int = 12) -> np.ndarray:
    """Mask of the pixels within ``tol`` (per channel) of a ``#rrggbb`` colour."""
    from sharedtable.viz.palette import rgb as hex_rgb

    return np.all(np.abs(px - np.array(hex_rgb(color))) <= tol, axis=-1)


def gif_frames(path) -> list[np.ndarray]:
    """Every frame of a GIF as composited RGB arrays, and nothing else."""
    from PIL import Image, ImageSequence

    with Image.open(path) as im:
        return [rgb(f.convert("RGB")) for f in ImageSequence.Iterator(im)]


def gif_durations(path) -> list[int]:
    """The delays [ms] of a GIF's frames."""
    from PIL import Image, ImageSequence

    with Image.open(path) as im:
        return [f.info["duration"] for f in ImageSequence.Iterator(im)]
