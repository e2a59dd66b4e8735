"""Writes the VTK ImageData fixtures of crates/lipvol-io/tests/fixtures/vti with VTK's own
vtkXMLImageDataWriter (pip install vtk), one file per encoding. Run once; the files are
committed so that the Rust tests need no VTK.

The volume: 5x4x3 points over the extent x 2..6, y -1..2, z 0..2, value
v = i + 10 j + 100 k (i, j, k counted from the extent's start), Origin (1.5, -2, 3),
Spacing (0.5, 1.25, 2), Direction a rotation about z by 30 degrees (row-major).
"""
import math
import sys

import numpy as np
import vtk
from vtk.util import numpy_support

out = sys.argv[1] if len(sys.argv) > 1 else "crates/lipvol-io/tests/fixtures/vti"


def image(dtype, with_second=False):
    img = vtk.vtkImageData()
    img.SetExtent(2, 6, -1, 2, 0, 2)
    img.SetOrigin(1.5, -2.0, 3.0)
    img.SetSpacing(0.5, 1.25, 2.0)
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    img.SetDirectionMatrix(c, -s, 0, s, c, 0, 0, 0, 1)
    k, j, i = np.meshgrid(np.arange(3), np.arange(4), np.arange(5), indexing="ij")
    v = (i + 10 * j + 100 * k).astype(dtype)
    arr = numpy_support.numpy_to_vtk(v.ravel(), deep=True)  # x fastest: C order of [k, j, i]
    arr.SetName("v")
    img.GetPointData().AddArray(arr)
    if with_second:
        w = numpy_support.numpy_to_vtk((2 * v.ravel()).astype(np.float64), deep=True)
        w.SetName("twice")
        img.GetPointData().AddArray(w)
        img.GetPointData().SetActiveScalars("twice")
    else:
        img.GetPointData().SetActiveScalars("v")
    return img


def write(name, img, mode, compress, encode=True, header64=False, big=False):
    w = vtk.vtkXMLImageDataWriter()
    w.SetFileName(f"{out}/{name}")
    w.SetInputData(img)
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary,
     "appended": w.SetDataModeToAppended}[mode]()
    w.SetEncodeAppendedData(1 if encode else 0)
    if compress:
        w.SetCompressorTypeToZLib()
        w.SetBlockSize(64)  # several blocks for 60 samples
    else:
        w.SetCompressorTypeToNone()
    if header64:
        w.SetHeaderTypeToUInt64()
    else:
        w.SetHeaderTypeToUInt32()
    if big:
        w.SetByteOrderToBigEndian()
    assert w.Write() == 1, name


write("ascii.vti", image(np.int16), "ascii", False)
write("binary.vti", image(np.float32), "binary", False)
write("binary_zlib.vti", image(np.float32), "binary", True, header64=True)
write("appended_raw.vti", image(np.uint16), "appended", False, encode=False)
write("appended_raw_zlib.vti", image(np.float64), "appended", True, encode=False)
write("appended_base64_zlib.vti", image(np.int32), "appended", True, encode=True, header64=True)
write("appended_base64.vti", image(np.uint8), "appended", False, encode=True)
write("big_endian.vti", image(np.int16), "appended", False, encode=False, big=True)
write("two_arrays.vti", image(np.float32, with_second=True), "appended", True, encode=False)
print("wrote", out)
