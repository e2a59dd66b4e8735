"""Files written by the libraries microscopists, radiologists and simulation users have —
tifffile (stacks, BigTIFF, zlib, OME-TIFF with physical sizes, slice directories), pydicom (a
synthetic oblique series in shuffled file order) and VTK's vtkXMLImageDataWriter — read by
``lipvol.open`` with the same samples, spacing and affine the writer was given."""

import math
import shutil

import numpy as np
import pytest

import lipvol


def ramp(shape_zyx, dtype):
    z, y, x = np.meshgrid(*[np.arange(n) for n in shape_zyx], indexing="ij")
    return (x + 10 * y + 100 * z).astype(dtype)


# ---- TIFF (tifffile) ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"compression": "zlib"},
        {"bigtiff": True},
        {"bigtiff": True, "compression": "zlib"},
    ],
    ids=["plain", "zlib", "bigtiff", "bigtiff-zlib"],
)
@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.int16, np.float32])
def test_tifffile_stacks(tmp_path, kw, dtype):
    tifffile = pytest.importorskip("tifffile")
    a = ramp((4, 6, 7), dtype)
    p = tmp_path / "stack.tif"
    tifffile.imwrite(p, a, photometric="minisblack", **kw)
    vol = lipvol.open(p)
    assert vol.info["format"] == "tiff"
    np.testing.assert_array_equal(vol.to_numpy(), a)


def test_ome_tiff_physical_sizes(tmp_path):
    tifffile = pytest.importorskip("tifffile")
    a = ramp((5, 6, 7), np.uint16)
    p = tmp_path / "cells.ome.tif"
    tifffile.imwrite(
        p, a, photometric="minisblack", ome=True, compression="zlib",
        metadata={"axes": "ZYX", "PhysicalSizeX": 0.2, "PhysicalSizeY": 0.3, "PhysicalSizeZ": 1.5},
    )
    vol = lipvol.open(p)
    np.testing.assert_array_equal(vol.to_numpy(), a)
    assert vol.spacing == pytest.approx((0.2, 0.3, 1.5))


def test_slice_directory_and_glob_in_natural_order(tmp_path):
    tifffile = pytest.importorskip("tifffile")
    a = ramp((11, 6, 7), np.uint16)
    d = tmp_path / "slices"
    d.mkdir()
    for k in range(11):
        tifffile.imwrite(d / f"img_{k}.tif", a[k])  # img_10 sorts after img_9
    (d / "README.txt").write_text("not a slice")
    for src in [d, d / "img_*.tif"]:
        np.testing.assert_array_equal(lipvol.open(src).to_numpy(), a)


# ---- DICOM (pydicom) ---------------------------------------------------------------------


def write_series(d, uid, n, r, c, p0, step, spacing, dtype, slope, intercept, order):
    pydicom = pytest.importorskip("pydicom")
    from pydicom.dataset import Dataset, FileMetaDataset
    from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid

    normal = np.cross(r, c)
    rows, cols = 7, 9
    y, x = np.mgrid[0:rows, 0:cols]
    for name_index, k in enumerate(order):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = CTImageStorage
        meta.MediaStorageSOPInstanceUID = generate_uid()
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        ds = Dataset()
        ds.file_meta = meta
        ds.SOPClassUID = CTImageStorage
        ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
        ds.SeriesInstanceUID = uid
        ds.Modality = "CT"
        ds.InstanceNumber = name_index + 1  # deliberately not the slice order
        ds.ImagePositionPatient = [f"{v:.6f}" for v in p0 + k * step * normal]
        ds.ImageOrientationPatient = [f"{v:.8f}" for v in list(r) + list(c)]
        ds.PixelSpacing = [str(spacing[0]), str(spacing[1])]
        ds.Rows, ds.Columns = rows, cols
        ds.SamplesPerPixel = 1
        ds.PhotometricInterpretation = "MONOCHROME2"
        bits = np.dtype(dtype).itemsize * 8
        ds.BitsAllocated, ds.BitsStored, ds.HighBit = bits, bits, bits - 1
        ds.PixelRepresentation = 1 if np.dtype(dtype).kind == "i" else 0
        ds.RescaleSlope, ds.RescaleIntercept = str(slope), str(intercept)
        ds.PixelData = (x + 10 * y + 100 * k).astype(dtype).tobytes()
        ds.save_as(d / f"IM{name_index:04d}", enforce_file_format=True)
    return rows, cols, normal


def test_pydicom_oblique_series(tmp_path):
    pytest.importorskip("pydicom")
    a, b = math.radians(25), math.radians(-15)
    r = np.array([math.cos(a), math.sin(a), 0.0])
    c = np.array([-math.sin(a) * math.cos(b), math.cos(a) * math.cos(b), math.sin(b)])
    p0 = np.array([-120.5, 33.0, 80.25])
    n, step, spacing = 6, 1.25, (0.6, 0.45)  # PixelSpacing: between rows, between columns
    order = [3, 0, 5, 1, 4, 2]
    rows, cols, normal = write_series(
        tmp_path, "1.2.826.0.1.3680043.8.498.7", n, r, c, p0, step, spacing, np.int16,
        1.5, -1000, order,
    )
    vol = lipvol.open(tmp_path)
    assert vol.info["format"] == "dicom"
    assert vol.info["frame"] == "LPS"
    assert vol.info["rescale"] == (1.5, -1000.0) or list(vol.info["rescale"]) == [1.5, -1000.0]
    z, y, x = np.meshgrid(np.arange(n), np.arange(rows), np.arange(cols), indexing="ij")
    np.testing.assert_allclose(vol.to_numpy(), 1.5 * (x + 10 * y + 100 * z) - 1000, rtol=0, atol=1e-3)
    want = np.eye(4)
    want[:3, 0] = r * spacing[1]
    want[:3, 1] = c * spacing[0]
    want[:3, 2] = normal * step
    want[:3, 3] = p0
    np.testing.assert_allclose(np.array(vol.affine), want, rtol=0, atol=1e-5)


def test_pydicom_two_series_and_a_gap(tmp_path):
    pytest.importorskip("pydicom")
    r, c = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    write_series(tmp_path, "1.2.3.1", 4, r, c, np.zeros(3), 2.0, (1, 1), np.uint16, 1, 0, [0, 1, 2, 3])
    other = tmp_path / "other"
    other.mkdir()
    write_series(other, "1.2.3.2", 3, r, c, np.zeros(3), 3.0, (1, 1), np.uint16, 1, 0, [0, 1, 2])
    for f in other.iterdir():
        shutil.move(f, tmp_path / f"B{f.name}")
    other.rmdir()
    with pytest.raises(lipvol.FileFormatError, match="2 series.*1.2.3.1.*1.2.3.2"):
        lipvol.open(tmp_path)
    vol = lipvol.open(tmp_path, series="1.2.3.2")
    assert vol.spacing == pytest.approx((1, 1, 3))
    assert vol.to_numpy().dtype == np.uint16
    (tmp_path / "IM0001").unlink()  # slice 1 of series 1.2.3.1: gaps 4, 2
    with pytest.raises(lipvol.FileFormatError, match="uneven slice spacing"):
        lipvol.open(tmp_path, series="1.2.3.1")


# ---- VTK ImageData (vtk) -----------------------------------------------------------------


@pytest.mark.parametrize("mode", ["ascii", "binary", "appended-raw", "appended-base64"])
@pytest.mark.parametrize("zlib", [False, True])
def test_vtk_image_data_writer(tmp_path, mode, zlib):
    vtk = pytest.importorskip("vtk", reason="pip vtk is large (~570 MB) and not installed")
    from vtk.util import numpy_support

    a = ramp((3, 4, 5), np.float32)
    img = vtk.vtkImageData()
    img.SetExtent(-1, 3, 0, 3, 2, 4)
    img.SetOrigin(2.0, -1.0, 0.5)
    img.SetSpacing(0.5, 0.75, 1.5)
    t = math.radians(40)
    img.SetDirectionMatrix(1, 0, 0, 0, math.cos(t), -math.sin(t), 0, math.sin(t), math.cos(t))
    arr = numpy_support.numpy_to_vtk(a.ravel(), deep=True)
    arr.SetName("ramp")
    img.GetPointData().SetScalars(arr)
    w = vtk.vtkXMLImageDataWriter()
    p = tmp_path / "v.vti"
    w.SetFileName(str(p))
    w.SetInputData(img)
    if mode == "ascii":
        w.SetDataModeToAscii()
    elif mode == "binary":
        w.SetDataModeToBinary()
    else:
        w.SetDataModeToAppended()
        w.SetEncodeAppendedData(mode == "appended-base64")
    w.SetCompressorTypeToZLib() if zlib else w.SetCompressorTypeToNone()
    assert w.Write() == 1
    vol = lipvol.open(p)
    np.testing.assert_array_equal(vol.to_numpy(), a)
    m = np.zeros((4, 4))
    m[3, 3] = 1
    dm = img.GetDirectionMatrix()
    d = np.array([[dm.GetElement(i, j) for j in range(3)] for i in range(3)])
    m[:3, :3] = d @ np.diag(img.GetSpacing())
    m[:3, 3] = np.array(img.GetOrigin()) + m[:3, :3] @ np.array([-1, 0, 2])
    np.testing.assert_allclose(np.array(vol.affine), m, rtol=0, atol=1e-12)
