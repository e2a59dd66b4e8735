"""Files written by SimpleITK (ITK's Python wheel) — MetaImage ``.mha``/``.mhd``, NIfTI
``.nii``/``.nii.gz`` and NRRD, plain and compressed, with an oblique direction — read by
``lipvol.open`` with the samples, spacing, direction and origin SimpleITK was given.

ITK's world is LPS. lipvol keeps the frame the file states (``info["frame"]``): MetaImage and
NRRD stay LPS; NIfTI is RAS, so the same grid has its x and y rows negated there."""

import subprocess

import numpy as np
import pytest

import lipvol

sitk = pytest.importorskip("SimpleITK")

EXTENSIONS = [".mha", ".mhd", ".nii", ".nii.gz", ".nrrd"]


def rotation(seed):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(q) < 0:  # NIfTI's qform (which ITK also writes) holds rotations only
        q[:, 0] = -q[:, 0]
    return q


def field(dtype, shape_zyx=(6, 8, 11)):
    z, y, x = np.meshgrid(*[np.arange(n) for n in shape_zyx], indexing="ij")
    return (3 * x + 7 * y + 11 * z + 5 * np.sin(x * y)).round().astype(dtype)


def expected_affine(spacing, origin, direction, frame):
    a = np.eye(4)
    a[:3, :3] = direction @ np.diag(spacing)
    a[:3, 3] = origin
    if frame == "RAS":
        a[:2] = -a[:2]
    return a


@pytest.mark.parametrize("compress", [False, True], ids=["plain", "compressed"])
@pytest.mark.parametrize("ext", EXTENSIONS)
@pytest.mark.parametrize("dtype", [np.uint8, np.int16, np.float32])
def test_simpleitk_files_read_with_their_geometry(tmp_path, ext, compress, dtype):
    data = field(dtype)
    spacing = (0.7, 1.3, 2.25)
    origin = (-12.5, 30.25, 4.0)
    direction = rotation(int(np.dtype(dtype).itemsize) + len(ext))
    img = sitk.GetImageFromArray(data)  # SimpleITK's NumPy order is [z, y, x], as lipvol's
    img.SetSpacing(spacing)
    img.SetOrigin(origin)
    img.SetDirection(tuple(direction.ravel()))
    p = tmp_path / f"v{ext}"
    sitk.WriteImage(img, str(p), compress)

    vol = lipvol.open(p)
    assert vol.dtype == np.dtype(dtype)
    assert vol.shape == data.shape
    np.testing.assert_array_equal(vol.to_numpy(), data)
    frame = vol.info["frame"]
    assert frame in ("LPS", "RAS")
    if ext.startswith(".nii"):
        assert frame == "RAS"
    else:
        assert frame == "LPS"
    # NIfTI stores the affine in float32: allow for its rounding there.
    tol = 1e-4 if ext.startswith(".nii") else 1e-9
    np.testing.assert_allclose(
        np.array(vol.affine), expected_affine(spacing, origin, direction, frame), rtol=0, atol=tol
    )


@pytest.mark.parametrize("ext", [".mha", ".nii.gz", ".nrrd"])
def test_simpleitk_reads_what_lipvol_wrote(cli, tmp_path, ext):
    """The other way: ``lipvol convert`` writes files SimpleITK reads with the same samples
    and geometry."""
    data = field(np.int16)
    direction = rotation(9)
    src = tmp_path / "src.mha"
    img = sitk.GetImageFromArray(data)
    img.SetSpacing((0.5, 0.75, 1.5))
    img.SetOrigin((1.0, -2.0, 3.5))
    img.SetDirection(tuple(direction.ravel()))
    sitk.WriteImage(img, str(src))
    out = tmp_path / f"out{ext}"
    proc = subprocess.run(
        [str(cli), "convert", str(src), str(out)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    back = sitk.ReadImage(str(out))
    np.testing.assert_array_equal(sitk.GetArrayFromImage(back), data)
    tol = 1e-5 if ext.startswith(".nii") else 1e-9
    np.testing.assert_allclose(back.GetSpacing(), img.GetSpacing(), rtol=0, atol=tol)
    np.testing.assert_allclose(back.GetOrigin(), img.GetOrigin(), rtol=0, atol=tol)
    np.testing.assert_allclose(back.GetDirection(), img.GetDirection(), rtol=0, atol=tol)
