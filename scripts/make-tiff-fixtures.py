"""Writes the TIFF fixtures of crates/lipvol-io/tests/fixtures/tiff with tifffile (the
library microscopists write TIFF with). Run once; the small files are committed.

The volume: 6x5x4 (x, y, z), value v = x + 10 y + 100 z; as a NumPy array a[z, y, x].
"""
import sys

import numpy as np
import tifffile

out = sys.argv[1] if len(sys.argv) > 1 else "crates/lipvol-io/tests/fixtures/tiff"
z, y, x = np.meshgrid(np.arange(4), np.arange(5), np.arange(6), indexing="ij")
v = x + 10 * y + 100 * z

tifffile.imwrite(f"{out}/stack_u16.tif", v.astype(np.uint16), photometric="minisblack")
tifffile.imwrite(f"{out}/stack_zlib_f32.tif", v.astype(np.float32), photometric="minisblack",
                 compression="zlib")
tifffile.imwrite(f"{out}/stack_lzw_i16.tif", (v - 200).astype(np.int16), photometric="minisblack",
                 compression="lzw")
tifffile.imwrite(f"{out}/bigtiff_u8.tif", (v % 256).astype(np.uint8), photometric="minisblack",
                 bigtiff=True)
tifffile.imwrite(f"{out}/ome.ome.tif", v.astype(np.uint16), photometric="minisblack", ome=True,
                 metadata={"axes": "ZYX", "PhysicalSizeX": 0.25, "PhysicalSizeY": 0.5,
                           "PhysicalSizeZ": 2.0})
# Two channels, channel 1 = 1000 + v: channel 0 is read.
tifffile.imwrite(f"{out}/ome_2ch.ome.tif",
                 np.stack([v, v + 1000], axis=1).astype(np.uint16), photometric="minisblack",
                 ome=True, metadata={"axes": "ZCYX", "PhysicalSizeX": 0.25,
                                     "PhysicalSizeY": 0.5, "PhysicalSizeZ": 2.0})
for k in range(4):
    # Numbered 1, 2, 3, 10: natural order differs from byte order.
    tifffile.imwrite(f"{out}/slices/s{[1, 2, 3, 10][k]}.tif", v[k].astype(np.uint16))
print("wrote", out)
