"""The volumes shipped in data/ (data/README.md), opened by lipvol, equal what pynrrd (an
independent NRRD reader) reads: sizes, spacing, sample type and every sample; the value
range lipvol reports is NumPy's. A missing file fails the test: the repository ships them.
"""

import numpy as np
import nrrd  # pynrrd: installed by scripts/test-python.sh
import pytest

import lipvol
from conftest import DATA

# From data/README.md.
SHIPPED = {
    "lobster.nrrd": ((301, 324, 56), np.uint8, (1.0, 1.0, 1.4)),
    "headsq.nrrd": ((64, 64, 93), np.int16, (3.2, 3.2, 1.5)),
    "embryo.nrrd": ((256, 256, 256), np.uint8, (1.0, 1.0, 1.0)),
    "stent.nrrd": ((128, 128, 256), np.int16, (1.0, 1.0, 1.0)),
}


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_volume_equals_pynrrd(name):
    path = DATA / name
    assert path.is_file(), f"{path} is missing: the repository ships it (data/README.md)"
    dims, dtype, spacing = SHIPPED[name]
    data, header = nrrd.read(str(path), index_order="C")  # [z, y, x]
    assert tuple(int(s) for s in header["sizes"]) == dims
    assert tuple(float(s) for s in header["spacings"]) == spacing
    assert data.dtype == dtype
    v = lipvol.open(path)
    assert v.dims == dims
    assert v.spacing == spacing
    assert v.dtype == data.dtype
    a = v.to_numpy()
    assert a.shape == data.shape
    assert a.dtype == data.dtype
    np.testing.assert_array_equal(a, data)
    assert v.value_range == (float(data.min()), float(data.max()))


def test_lobster_value_classes():
    """data/README.md: 0 outside the CT field of view, resin 5-22, tissue around 140."""
    data, _ = nrrd.read(str(DATA / "lobster.nrrd"), index_order="C")
    assert (data == 0).mean() > 0.05
    assert ((data >= 5) & (data <= 22)).mean() > 0.1
    assert (data >= 100).sum() > 1000


def test_shipped_nifti_equals_nibabel():
    """data/anatomical.nii (NiBabel's example brain MRI: big-endian int16, x axis flipped in
    the sform) opens with nibabel's samples, affine and RAS frame."""
    nib = pytest.importorskip("nibabel")
    path = DATA / "anatomical.nii"
    assert path.is_file(), f"{path} is missing: the repository ships it (data/README.md)"
    img = nib.load(str(path))
    want = np.asarray(img.dataobj)  # [x, y, z], big-endian int16
    assert want.dtype == np.dtype(">i2")
    v = lipvol.open(path)
    assert v.info["format"] == "nifti" and v.info["frame"] == "RAS"
    assert v.dims == (33, 41, 25)
    assert v.dtype == np.int16  # the native type (no scaling in the header)
    np.testing.assert_array_equal(v.to_numpy(), want.T)
    np.testing.assert_allclose(np.array(v.affine), img.affine, rtol=0, atol=1e-9)
    assert v.affine[0][0] == -2.0  # index x runs to world -x (right to left)
