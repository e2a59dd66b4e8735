"""Writes the fuzzing seed corpus fuzz/seeds/TARGET/ from small files written by the
libraries users have (pynrrd, nibabel, NumPy) and the committed reader fixtures."""
import glob
import os
import shutil

import nibabel
import nrrd
import numpy as np

S = "fuzz/seeds"
F = "crates/lipvol-io/tests/fixtures"
for t in ["nrrd", "npy", "nifti", "metaimage", "tiff", "vti", "dicom"]:
    os.makedirs(f"{S}/{t}", exist_ok=True)
v = (np.arange(60).reshape(3, 4, 5) * 7 % 251).astype(np.uint8)
for enc in ["raw", "gzip", "ascii"]:
    nrrd.write(f"{S}/nrrd/{enc}.nrrd", v.astype(np.int16), {"encoding": enc,
               "space": "left-posterior-superior",
               "space directions": [[0.5, 0, 0], [0, 0.7, 0.1], [0, 0, 2]],
               "space origin": [1, 2, 3]})
for dt in ["<u1", ">i2", "<f4", "<f8"]:
    np.save(f"{S}/npy/{dt[1:]}.npy", v.astype(dt))
np.save(f"{S}/npy/fortran.npy", np.asfortranarray(v.astype("<u2")))
aff = np.array([[0.5, 0.1, 0, 1], [0, 0.7, 0, 2], [0, 0, 2, 3], [0, 0, 0, 1]])
img = nibabel.Nifti1Image(v.astype(np.int16), aff)
img.header.set_slope_inter(2.0, -3.0)
nibabel.save(img, f"{S}/nifti/one.nii")
nibabel.save(nibabel.Nifti2Image(v.astype(np.float32), aff), f"{S}/nifti/two.nii")
for name, extra, data in [
    ("raw.mha", "", v.tobytes()),
    ("msb.mha", "BinaryDataByteOrderMSB = True\n", v.astype(">u2").tobytes()),
]:
    et = "MET_UCHAR" if "msb" not in name else "MET_USHORT"
    head = (f"ObjectType = Image\nNDims = 3\nDimSize = 5 4 3\nElementType = {et}\n"
            f"ElementSpacing = 0.5 0.7 2\nOffset = 1 2 3\nTransformMatrix = 0 1 0 -1 0 0 0 0 1\n"
            f"{extra}ElementDataFile = LOCAL\n")
    open(f"{S}/metaimage/{name}", "wb").write(head.encode() + data)
import zlib
head = ("ObjectType = Image\nNDims = 3\nDimSize = 5 4 3\nElementType = MET_UCHAR\n"
        "CompressedData = True\nElementDataFile = LOCAL\n")
open(f"{S}/metaimage/zlib.mha", "wb").write(head.encode() + zlib.compress(v.tobytes()))
for f in glob.glob(f"{F}/tiff/*.tif"):
    shutil.copy(f, f"{S}/tiff/")
for f in glob.glob(f"{F}/vti/*.vti"):
    shutil.copy(f, f"{S}/vti/")
sep = b"\0LIPVOL-NEXT-FILE\0"
ct = [open(f, "rb").read() for f in sorted(glob.glob(f"{F}/dicom/series/*.dcm"))]
mr = [open(f, "rb").read() for f in sorted(glob.glob(f"{F}/dicom/series/mr*"))]
open(f"{S}/dicom/ct4", "wb").write(sep.join(ct))
open(f"{S}/dicom/mr2", "wb").write(sep.join(mr[:2]))
open(f"{S}/dicom/one", "wb").write(ct[0])
shutil.copy(f"{F}/dicom/jpeg2000.dcm", f"{S}/dicom/")
print("seeds written")
