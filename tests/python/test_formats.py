"""Files written by nibabel (NIfTI-1, NIfTI-2, pairs, gzip, sform/qform, scaling) read by
``lipvol.open`` with the same samples and the same affine as nibabel itself reads them."""

import numpy as np
import pytest

import lipvol

nib = pytest.importorskip("nibabel")


def oblique_affine(seed=0):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    a = np.eye(4)
    a[:3, :3] = q @ np.diag([0.7, 1.3, 2.1])
    a[:3, 3] = rng.uniform(-50, 50, size=3)
    return a


def field(dtype, shape=(9, 7, 5)):
    x, y, z = np.meshgrid(*[np.arange(n) for n in shape], indexing="ij")
    return (10 * np.sin(0.5 * x) + y * z).astype(dtype)  # [x, y, z], as nibabel holds it


def check(path, data_xyz, affine):
    vol = lipvol.open(path)
    assert vol.info["format"] == "nifti"
    np.testing.assert_array_equal(vol.to_numpy(), data_xyz.T)  # lipvol is [z, y, x]
    np.testing.assert_allclose(np.array(vol.affine), affine, rtol=0, atol=1e-9)
    return vol


@pytest.mark.parametrize("dtype", [np.uint8, np.int16, np.uint16, np.int32, np.float32, np.float64])
@pytest.mark.parametrize("name", ["v.nii", "v.nii.gz"])
def test_nifti1_oblique_sform(tmp_path, dtype, name):
    data = field(dtype)
    img = nib.Nifti1Image(data, oblique_affine())
    p = tmp_path / name
    nib.save(img, str(p))
    loaded = nib.load(str(p))
    vol = check(p, data, loaded.affine)
    assert vol.info["frame"] == "RAS"
    assert vol.dtype == np.dtype(dtype)


def test_qform_only_and_pixdim_only(tmp_path):
    data = field(np.int16)
    img = nib.Nifti1Image(data, oblique_affine(1))
    img.header.set_sform(None, code=0)
    img.header.set_qform(oblique_affine(1), code=1)
    p = tmp_path / "q.nii"
    nib.save(img, str(p))
    loaded = nib.load(str(p))
    assert int(loaded.header["sform_code"]) == 0 and int(loaded.header["qform_code"]) == 1
    check(p, data, loaded.header.get_qform())
    # Neither code: pixdim alone, no frame.
    img = nib.Nifti1Image(data, np.diag([0.5, 2.0, 3.0, 1.0]))
    img.header.set_sform(None, code=0)
    img.header.set_qform(None, code=0)
    p = tmp_path / "none.nii"
    nib.save(img, str(p))
    vol = check(p, data, np.diag([0.5, 2.0, 3.0, 1.0]))
    # nibabel may still write a qform code on save: a frame only when a code is set.
    h = nib.load(str(p)).header
    coded = int(h["sform_code"]) > 0 or int(h["qform_code"]) > 0
    assert vol.info["frame"] == ("RAS" if coded else None)


def test_scaling_gives_float32(tmp_path):
    data = field(np.int16)
    img = nib.Nifti1Image(data, np.eye(4))
    img.header.set_slope_inter(2.5, -7.0)
    p = tmp_path / "s.nii"
    nib.save(img, str(p))
    loaded = nib.load(str(p))
    vol = lipvol.open(p)
    assert vol.dtype == np.float32
    assert vol.info["rescale"] == (2.5, -7.0)
    np.testing.assert_array_equal(vol.to_numpy(), loaded.get_fdata().astype(np.float32).T)


def test_pair_and_nifti2(tmp_path):
    data = field(np.float32)
    a = oblique_affine(2)
    nib.save(nib.Nifti1Pair(data, a), str(tmp_path / "p.img"))
    for name in ["p.hdr", "p.img"]:
        check(tmp_path / name, data, nib.load(str(tmp_path / "p.hdr")).affine)
    nib.save(nib.Nifti2Image(data, a), str(tmp_path / "v2.nii"))
    check(tmp_path / "v2.nii", data, nib.load(str(tmp_path / "v2.nii")).affine)


def test_oblique_scan_renders_as_the_resampled_one(tmp_path):
    """A NIfTI whose axes are a permutation with flips of the world's renders the same
    image as the axis-aligned array that nibabel's reorientation gives."""
    data = field(np.float32, (12, 10, 8))
    a = np.array([[0.0, -1.5, 0.0, 20.0], [1.0, 0.0, 0.0, -3.0], [0.0, 0.0, 2.0, 5.0], [0, 0, 0, 1]])
    p = tmp_path / "perm.nii"
    nib.save(nib.Nifti1Image(data, a), str(p))
    oblique = lipvol.open(p)
    canon = nib.as_closest_canonical(nib.load(str(p)))  # axes along +x, +y, +z
    c = canon.affine
    assert np.allclose(c[:3, :3], np.diag(np.diag(c[:3, :3])))
    aligned = lipvol.Volume.from_numpy(
        np.ascontiguousarray(np.asanyarray(canon.dataobj).T),
        spacing=tuple(np.diag(c)[:3]),
        origin=tuple(c[:3, 3]),
    )
    np.testing.assert_allclose(oblique.bounds, aligned.bounds, atol=1e-9)
    cam = lipvol.Camera.orbit(azimuth=30, elevation=25)
    iso = float(np.median(data))
    r1 = lipvol.Renderer(oblique).render(iso, camera=cam, width=64, height=48)
    r2 = lipvol.Renderer(aligned).render(iso, camera=cam, width=64, height=48)
    hit1, hit2 = np.isfinite(r1.depth), np.isfinite(r2.depth)
    assert hit1.sum() > 200
    assert (hit1 != hit2).sum() <= 3  # only silhouette-grazing rays may differ by rounding
    both = hit1 & hit2
    np.testing.assert_allclose(r1.depth[both], r2.depth[both], rtol=1e-9)
