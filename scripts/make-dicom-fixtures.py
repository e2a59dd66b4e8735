"""Writes the DICOM fixtures of crates/lipvol-io/tests/fixtures/dicom with pydicom: synthetic
series of known geometry. Run once; the small files are committed (tests/python also writes
fresh ones with pydicom when it is installed).

Series "ct" (4 slices, int16, RescaleSlope 2, RescaleIntercept -1024), oblique:
  r = (cos 20, sin 20, 0), c = (-sin 20 cos 30, cos 20 cos 30, sin 30) (row, column directions),
  PixelSpacing [0.7, 0.8] (between rows, between columns), slice k at P0 + 2.5 k (r x c),
  P0 = (-10, 20, 30); stored value x + 10 y + 100 k (x column, y row).
  The files are named so that neither name nor InstanceNumber order is the slice order.
Series "mr" (3 slices, uint16, no rescale, axial) in the same directory.
"jpeg2000.dcm": one slice whose transfer syntax is JPEG 2000 (refused by name).
"""
import math
import sys

import numpy as np
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.encaps import encapsulate
from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, JPEG2000Lossless, generate_uid

out = sys.argv[1] if len(sys.argv) > 1 else "crates/lipvol-io/tests/fixtures/dicom"
ROWS, COLS = 5, 6


def geometry(a_deg=20.0, b_deg=30.0):
    a, b = math.radians(a_deg), math.radians(b_deg)
    r = np.array([math.cos(a), math.sin(a), 0.0])
    c = np.array([-math.sin(a) * math.cos(b), math.cos(a) * math.cos(b), math.sin(b)])
    return r, c, np.cross(r, c)


def slice_ds(series_uid, k, pos, r, c, values, dtype, slope=None, intercept=None,
             instance=1, ts=ExplicitVRLittleEndian, pixel_bytes=None, desc="ct"):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CTImageStorage
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ts
    ds = Dataset()
    ds.file_meta = meta
    ds.SOPClassUID = CTImageStorage
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.StudyInstanceUID = "1.2.826.0.1.3680043.8.498.1"
    ds.SeriesInstanceUID = series_uid
    ds.SeriesDescription = desc
    ds.Modality = "CT"
    ds.InstanceNumber = instance
    ds.ImagePositionPatient = [f"{v:.6f}" for v in pos]
    ds.ImageOrientationPatient = [f"{v:.8f}" for v in list(r) + list(c)]
    ds.PixelSpacing = ["0.7", "0.8"]
    ds.SliceThickness = "2.5"
    ds.Rows, ds.Columns = ROWS, COLS
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    bits = np.dtype(dtype).itemsize * 8
    ds.BitsAllocated, ds.BitsStored, ds.HighBit = bits, bits, bits - 1
    ds.PixelRepresentation = 1 if np.dtype(dtype).kind == "i" else 0
    if slope is not None:
        ds.RescaleSlope, ds.RescaleIntercept = str(slope), str(intercept)
    if pixel_bytes is not None:
        ds.PixelData = pixel_bytes
        ds["PixelData"].VR = "OB"
    else:
        ds.PixelData = values.astype(dtype).tobytes()
    return ds


def ct_series():
    r, c, n = geometry()
    p0 = np.array([-10.0, 20.0, 30.0])
    y, x = np.mgrid[0:ROWS, 0:COLS]
    uid = "1.2.826.0.1.3680043.8.498.100"
    # File name -> slice index: neither the names nor InstanceNumber follow the slices.
    for name, k, inst in [("b.dcm", 2, 7), ("d.dcm", 0, 3), ("a.dcm", 3, 1), ("c.dcm", 1, 9)]:
        ds = slice_ds(uid, k, p0 + 2.5 * k * n, r, c, x + 10 * y + 100 * k, np.int16,
                      slope=2, intercept=-1024, instance=inst)
        ds.save_as(f"{out}/series/{name}", enforce_file_format=True)


def mr_series():
    r, c = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    y, x = np.mgrid[0:ROWS, 0:COLS]
    uid = "1.2.826.0.1.3680043.8.498.200"
    for k in range(3):
        ds = slice_ds(uid, k, [0.0, 0.0, 4.0 * k], r, c, x + 10 * y + 100 * k, np.uint16,
                      instance=k + 1, desc="mr")
        ds.save_as(f"{out}/series/mr{k}", enforce_file_format=True)


def jpeg2000():
    r, c, _ = geometry()
    ds = slice_ds("1.2.826.0.1.3680043.8.498.300", 0, [0, 0, 0], r, c, None, np.uint16,
                  ts=JPEG2000Lossless, pixel_bytes=encapsulate([b"\xff\x4f\xff\x51" + b"\0" * 40]))
    ds.save_as(f"{out}/jpeg2000.dcm", enforce_file_format=True)


import os
os.makedirs(f"{out}/series", exist_ok=True)
ct_series()
mr_series()
jpeg2000()
print("wrote", out)
