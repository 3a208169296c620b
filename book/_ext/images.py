"""Local Sphinx extension: the chapters' figures re-encoded as palette PNGs when that loses
nothing a reader can see (issue 20: a chapter's first visit under 2 MB).

matplotlib writes its figures as 32-bit RGBA PNGs; a line plot has few colours besides the
anti-aliasing of its edges, and as a 256-colour palette PNG it is about a quarter of the size.
Once the site is written, each ``_images/*.png`` is quantised (Pillow's octree, no dithering)
and the result kept only when it is smaller and its peak signal-to-noise ratio against the
original is at least :data:`MIN_PSNR` dB (the figures measured 41.5 to 43.1 dB; a photograph
or a smooth gradient would fall below it and stay as it is). A palette PNG is left alone, so a
rebuild does not quantise twice.

Example
-------
>>> import tempfile
>>> from PIL import Image
>>> f = Path(tempfile.mkdtemp()) / "plot.png"
>>> colours = np.array([[255, 255, 255, 255], [31, 119, 180, 255], [255, 127, 14, 255]])
>>> pixels = colours[np.random.default_rng(0).integers(0, 3, (64, 64))].astype(np.uint8)
>>> Image.fromarray(pixels, "RGBA").save(f)
>>> requantise(f), Image.open(f).mode
(True, 'P')
>>> requantise(f)
False
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from PIL import Image
from sphinx.application import Sphinx

MIN_PSNR = 40.0  # dB


def psnr(a: Image.Image, b: Image.Image) -> float:
    """Peak signal-to-noise ratio of ``b`` against ``a`` over their RGBA channels, in dB."""
    x = np.asarray(a.convert("RGBA"), dtype=float)
    y = np.asarray(b.convert("RGBA"), dtype=float)
    mse = float(((x - y) ** 2).mean())
    return float("inf") if mse == 0 else 10 * np.log10(255**2 / mse)


def requantise(path: Path) -> bool:
    """Rewrite ``path`` as a palette PNG if that is smaller and faithful; True if it did."""
    with Image.open(path) as im:
        if im.mode == "P":
            return False
        original = im.convert("RGBA")
    palette = original.quantize(colors=256, method=Image.Quantize.FASTOCTREE,
                                dither=Image.Dither.NONE)
    data = io.BytesIO()
    palette.save(data, "PNG", optimize=True)
    if data.tell() >= path.stat().st_size or psnr(original, palette) < MIN_PSNR:
        return False
    path.write_bytes(data.getvalue())
    return True


def _requantise_all(app: Sphinx, exception: Exception | None) -> None:
    if exception is not None or app.builder.format != "html":
        return
    for png in sorted((Path(app.outdir) / "_images").glob("*.png")):
        requantise(png)


def setup(app: Sphinx) -> dict:
    """Register the hook (Sphinx entry point)."""
    app.connect("build-finished", _requantise_all)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
