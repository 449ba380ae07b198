"""Five frames of a GIF side by side: ``python docs/img/make_strip.py IN.gif OUT.png [N]``."""

from __future__ import annotations

import sys

from PIL import Image, ImageSequence


def main(source: str, target: str, n: int = 5) -> None:
    frames = [f.convert("RGB") for f in ImageSequence.Iterator(Image.open(source))]
    picked = [frames[round(i * (len(frames) - 1) / (n - 1))] for i in range(n)]
    w, h = picked[0].size
    strip = Image.new("RGB", (w * n, h))
    for i, frame in enumerate(picked):
        strip.paste(frame, (i * w, 0))
    strip.save(target)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 5)
