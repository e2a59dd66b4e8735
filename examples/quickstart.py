"""Quickstart: the lobster at five thresholds, as one contact sheet.

    pip install .  pillow          # from the repository root
    python examples/quickstart.py  # writes lobster-sheet.png

Reads data/lobster.nrrd (the CT scan of Stander & Hart's paper: 301 x 324 x 56 uint8,
spacing 1 x 1 x 1.4), builds the renderer's hierarchy once, renders the iso-surface at five
thresholds, and lays the images out side by side with each threshold printed under its
image. The same image through the CLI:

    lipvol render data/lobster.nrrd --iso 40 -o lobster-40.png --size 320x320
"""

import argparse
import pathlib
import sys
import time

import numpy as np

import lipvol

try:
    from PIL import Image, ImageDraw, ImageFont
except ImportError:  # pragma: no cover
    sys.exit("this example draws the sheet with Pillow: pip install pillow")

HERE = pathlib.Path(__file__).resolve().parent
LOBSTER = HERE.parent / "data" / "lobster.nrrd"

# 15: the resin block the lobster is set in; 40: the whole lobster (legs and antennae
# intact); 80: between the resin and tissue peaks; 110 and 140: towards the tissue peak,
# where only the denser shell is left.
THRESHOLDS = (15, 40, 80, 110, 140)


def label_font(size):
    try:
        return ImageFont.load_default(size=size)  # Pillow >= 10.1: a scalable font
    except TypeError:  # pragma: no cover - older Pillow: the fixed bitmap font
        return ImageFont.load_default()


def contact_sheet(images, labels, label_height=36, gap=6, background=(24, 24, 24)):
    """Images side by side on one canvas, each with its label centred underneath."""
    h, w = images[0].shape[:2]
    n = len(images)
    sheet = Image.new("RGB", (n * w + (n + 1) * gap, h + label_height + 2 * gap), background)
    draw = ImageDraw.Draw(sheet)
    font = label_font(int(label_height * 0.6))
    for i, (img, text) in enumerate(zip(images, labels)):
        x = gap + i * (w + gap)
        tile = Image.fromarray(img, "RGBA")
        sheet.paste(tile, (x, gap), tile)
        left, top, right, bottom = draw.textbbox((0, 0), text, font=font)
        tx = x + (w - (right - left)) // 2 - left
        ty = gap + h + (label_height - (bottom - top)) // 2 - top
        draw.text((tx, ty), text, fill=(235, 235, 235), font=font)
    return sheet


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", default="lobster-sheet.png", help="contact sheet PNG")
    ap.add_argument("--size", type=int, default=320, help="side of each image in pixels")
    ap.add_argument("--isos", type=float, nargs="+", default=THRESHOLDS, help="thresholds")
    ap.add_argument("--method", default=lipvol.DEFAULT_METHOD, choices=lipvol.METHODS)
    args = ap.parse_args(argv)

    volume = lipvol.open(LOBSTER)
    print(f"{LOBSTER.name}: {volume}, values {volume.value_range}")
    t0 = time.perf_counter()
    renderer = lipvol.Renderer(volume)  # the threshold-independent hierarchy, once
    print(f"hierarchy built in {1e3 * (time.perf_counter() - t0):.0f} ms")

    camera = lipvol.Camera.orbit()  # the CLI's default view
    images, labels = [], []
    for iso in args.isos:
        res = renderer.render(iso, camera=camera, width=args.size, height=args.size, method=args.method)
        hit = np.isfinite(res.depth).mean()
        s = res.stats
        print(
            f"iso {iso:g}: {s['render_ms']:.0f} ms, {100 * hit:.0f}% of pixels hit, "
            f"{s['samples_per_ray_hit']:.1f} samples per hit ray"
        )
        images.append(res.image)
        labels.append(f"iso = {iso:g}")

    sheet = contact_sheet(images, labels)
    sheet.save(args.output)
    print(f"wrote {args.output} ({sheet.width} x {sheet.height})")


if __name__ == "__main__":
    main()
