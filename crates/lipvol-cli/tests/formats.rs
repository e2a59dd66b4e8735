//! The file formats end to end: `convert` between them keeps type, spacing and affine (the
//! renders of every copy are the same image), `--format` forces a reader, and each format's
//! bad input is refused with exit code 2, a message naming the file and the problem, and
//! no output left behind.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use flate2::Compression;
use flate2::write::GzEncoder;

fn lipvol(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(args)
        .output()
        .expect("run lipvol")
}

fn ok(o: &Output) -> &Output {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn info(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&ok(&lipvol(&["info", s(p), "--json"])).stdout).unwrap()
}

/// A NRRD with rotated, anisotropic axes and a non-zero origin, in LPS.
fn oblique_nrrd(dir: &Path) -> PathBuf {
    let (nx, ny, nz) = (12, 10, 8);
    let mut data = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let (x, y, z) = (i as f32 - 5.5, j as f32 - 4.5, k as f32 - 3.5);
                data.extend_from_slice(&(x * x + 2.0 * y * y + 3.0 * z * z).to_le_bytes());
            }
        }
    }
    let mut b = format!(
        "NRRD0004\ntype: float\ndimension: 3\nspace: left-posterior-superior\nsizes: {nx} {ny} {nz}\n\
         space directions: (0.6,0.8,0) (-1.6,1.2,0) (0,0,1.5)\nspace origin: (10,-4,2)\n\
         endian: little\nencoding: raw\n\n"
    )
    .into_bytes();
    b.extend(data);
    let p = dir.join("oblique.nrrd");
    std::fs::write(&p, b).unwrap();
    p
}

/// The depth image of a small render (float32 `.npy`, +inf where nothing is hit).
fn depth(input: &Path, dir: &Path) -> Vec<f32> {
    let (png, npy) = (dir.join("d.png"), dir.join("d.npy"));
    ok(&lipvol(&[
        "render",
        s(input),
        "--iso",
        "20",
        "--size",
        "48",
        "-o",
        s(&png),
        "--depth",
        s(&npy),
        "-q",
    ]));
    let b = std::fs::read(&npy).unwrap();
    let header = u16::from_le_bytes([b[8], b[9]]) as usize;
    b[10 + header..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// Depth images of the same surface: hit where the other hits (but for a few grazing
/// silhouette rays) at the same distance up to rounding of the stored affine.
fn same_depth(a: &[f32], b: &[f32], what: &str) {
    assert_eq!(a.len(), b.len());
    let hits = a.iter().filter(|v| v.is_finite()).count();
    assert!(hits > a.len() / 10, "{what}: too few hits ({hits})");
    let mut flips = 0;
    for (x, y) in a.iter().zip(b) {
        match (x.is_finite(), y.is_finite()) {
            (true, true) => assert!((x - y).abs() <= 1e-4 * x.abs(), "{what}: {x} vs {y}"),
            (false, false) => {}
            _ => flips += 1,
        }
    }
    assert!(
        flips * 200 <= a.len(),
        "{what}: {flips} pixels hit in one image only"
    );
}

#[test]
fn convert_keeps_type_spacing_and_affine() {
    let dir = tempfile::tempdir().unwrap();
    let src = oblique_nrrd(dir.path());
    let want = info(&src);
    assert_eq!(want["axis_aligned"], false);
    assert_eq!(want["frame"], "LPS");
    let image = depth(&src, dir.path());
    for name in ["c.nii", "c.nii.gz", "c.mha", "c.mhd", "c.nrrd"] {
        let out = dir.path().join(name);
        ok(&lipvol(&["convert", s(&src), s(&out)]));
        let got = info(&out);
        assert_eq!(got["dims"], want["dims"], "{name}");
        assert_eq!(got["dtype"], want["dtype"], "{name}");
        assert_eq!(got["value_range"], want["value_range"], "{name}");
        // The world is the same place; NIfTI states it in RAS (x and y negated).
        let flip = if name.starts_with("c.nii") { -1.0 } else { 1.0 };
        for r in 0..3 {
            for c in 0..4 {
                let w = want["affine"][r][c].as_f64().unwrap() * if r < 2 { flip } else { 1.0 };
                let g = got["affine"][r][c].as_f64().unwrap();
                assert!((w - g).abs() < 1e-5, "{name} [{r}][{c}]: {g} vs {w}");
            }
        }
        // Same samples, same geometry: the same picture, except that NIfTI's world is
        // turned by 180 degrees about z, which the default camera sees differently.
        if flip == 1.0 {
            same_depth(&depth(&out, dir.path()), &image, name);
        }
    }
    // .npy keeps the samples only, and says so.
    let npy = dir.path().join("c.npy");
    let o = ok(&lipvol(&["convert", s(&src), s(&npy)])).clone();
    assert!(String::from_utf8_lossy(&o.stderr).contains("keeps no spacing"));
    assert_eq!(info(&npy)["value_range"], want["value_range"]);
}

#[test]
fn info_prints_the_affine_and_frame() {
    let dir = tempfile::tempdir().unwrap();
    let src = oblique_nrrd(dir.path());
    let o = ok(&lipvol(&["info", s(&src)])).clone();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("affine      index (i, j, k) to world (LPS), oblique axes"),
        "{text}"
    );
    assert!(text.contains("10.000000"), "{text}");
}

#[test]
fn format_option_forces_the_reader() {
    let dir = tempfile::tempdir().unwrap();
    let src = oblique_nrrd(dir.path());
    let nii = dir.path().join("c.nii");
    ok(&lipvol(&["convert", s(&src), s(&nii)]));
    let dat = dir.path().join("scan.dat");
    std::fs::copy(&nii, &dat).unwrap();
    // Told by content without an extension to go on.
    assert_eq!(info(&dat)["format"], "nifti");
    let forced = ok(&lipvol(&["info", s(&dat), "--format", "nifti", "--json"])).clone();
    let j: serde_json::Value = serde_json::from_slice(&forced.stdout).unwrap();
    assert_eq!(j["format"], "nifti");
    let o = lipvol(&["info", s(&dat), "--format", "metaimage"]);
    assert_eq!(o.status.code(), Some(2));
    let o = lipvol(&["info", s(&dat), "--format", "jpeg"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nifti"));
}

fn gz(b: &[u8]) -> Vec<u8> {
    let mut e = GzEncoder::new(Vec::new(), Compression::default());
    e.write_all(b).unwrap();
    e.finish().unwrap()
}

/// Renders and converts `volume`: both exit 2, name the file and `needles`, leave nothing.
fn refused(volume: &Path, needles: &[&str]) {
    let out = tempfile::tempdir().unwrap();
    let png = out.path().join("o.png");
    let nii = out.path().join("o.nii");
    for args in [
        vec!["render", s(volume), "--iso", "1", "-o", s(&png), "-q"],
        vec!["convert", s(volume), s(&nii)],
    ] {
        let o = lipvol(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(s(volume)), "names the file: {err}");
        for n in needles {
            assert!(err.contains(n), "mentions {n:?}: {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
    assert_eq!(
        std::fs::read_dir(out.path()).unwrap().count(),
        0,
        "no output left"
    );
}

#[test]
fn bad_input_of_each_format_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let src = oblique_nrrd(dir.path());
    let nii = dir.path().join("good.nii");
    ok(&lipvol(&["convert", s(&src), s(&nii)]));
    let good = std::fs::read(&nii).unwrap();
    let put = |name: &str, b: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, b).unwrap();
        p
    };
    // NIfTI: cut header, cut data, unsupported type, gzip trailer cut off or wrong.
    refused(&put("head.nii", &good[..100]), &["cut off"]);
    refused(&put("data.nii", &good[..good.len() - 10]), &["holds"]);
    let mut t = good.clone();
    t[70..72].copy_from_slice(&32i16.to_le_bytes());
    refused(&put("type.nii", &t), &["complex64"]);
    let z = gz(&good);
    refused(&put("cut.nii.gz", &z[..z.len() - 6]), &["cut off"]);
    let mut crc = z.clone();
    let n = crc.len();
    crc[n - 6] ^= 0xff;
    refused(&put("crc.nii.gz", &crc), &["corrupt"]);
    // MetaImage: no data file field, a missing data file, short data, an absurd size.
    let head = "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\n";
    refused(&put("nofile.mha", head.as_bytes()), &["ElementDataFile"]);
    refused(
        &put(
            "missing.mhd",
            format!("{head}ElementDataFile = gone.raw\n").as_bytes(),
        ),
        &["gone.raw"],
    );
    refused(
        &put(
            "short.mha",
            format!("{head}ElementDataFile = LOCAL\nabc").as_bytes(),
        ),
        &["64 bytes"],
    );
    let huge = head.replace("4 4 4", "90000 90000 90000");
    refused(
        &put(
            "huge.mha",
            format!("{huge}ElementDataFile = LOCAL\n").as_bytes(),
        ),
        &["bytes"],
    );
    // NRRD: a gzip stream whose trailer is cut off (all samples present).
    let mut nrrd =
        b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n\n".to_vec();
    let g = gz(&[9; 8]);
    nrrd.extend_from_slice(&g[..g.len() - 8]);
    refused(&put("trailer.nrrd", &nrrd), &["cut off"]);
}

#[test]
fn zarr_stores_are_refused_naming_the_python_reader() {
    // Zarr is read by the Python package (docs/ARCHITECTURE.md, "Zarr"): the CLI says so
    // and where, for a v2 and a v3 store, not "none of its files is a slice".
    let dir = tempfile::tempdir().unwrap();
    let v2 = dir.path().join("scan.zarr");
    std::fs::create_dir_all(v2.join("0")).unwrap();
    std::fs::write(v2.join(".zgroup"), br#"{"zarr_format": 2}"#).unwrap();
    let v3 = dir.path().join("image");
    std::fs::create_dir_all(&v3).unwrap();
    std::fs::write(v3.join("zarr.json"), br#"{"zarr_format": 3}"#).unwrap();
    for store in [&v2, &v3] {
        refused(store, &["is a Zarr store", "lipvol.open_zarr(path)"]);
        let o = lipvol(&["info", s(store)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("lipvol.open_zarr(path)"), "{err}");
    }
}

#[test]
fn convert_refuses_formats_it_cannot_write() {
    let dir = tempfile::tempdir().unwrap();
    let src = oblique_nrrd(dir.path());
    for (out, word) in [("x.png", "output format"), ("x.raw", "does not write")] {
        let p = dir.path().join(out);
        let o = lipvol(&["convert", s(&src), s(&p)]);
        assert_eq!(o.status.code(), Some(2));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(word),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!p.exists());
    }
}

fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../lipvol-io/tests/fixtures")
        .join(rel)
}

#[test]
fn info_of_vti_tiff_and_dicom() {
    // VTK: the Direction (30 degrees about z) is in the affine; no frame.
    let v = info(&fixture("vti/appended_base64_zlib.vti"));
    assert_eq!(v["format"], "vti");
    assert_eq!(v["axis_aligned"], false);
    assert!(v["frame"].is_null());
    let a = &v["affine"];
    let c = 30f64.to_radians().cos();
    assert!((a[0][0].as_f64().unwrap() - 0.5 * c).abs() < 1e-12, "{a}");
    // OME-TIFF: the physical sizes are the spacing.
    let t = info(&fixture("tiff/ome.ome.tif"));
    assert_eq!(t["format"], "tiff");
    assert_eq!(t["affine"][2][2], 2.0);
    // DICOM: the chosen series, in LPS, oblique, rescaled.
    let dir = fixture("dicom/series");
    let o = ok(&lipvol(&[
        "info",
        s(&dir),
        "--series",
        "1.2.826.0.1.3680043.8.498.100",
        "--json",
    ]))
    .stdout
    .clone();
    let d: serde_json::Value = serde_json::from_slice(&o).unwrap();
    assert_eq!(d["format"], "dicom");
    assert_eq!(d["frame"], "LPS");
    assert_eq!(d["axis_aligned"], false);
    assert_eq!(d["affine"][0][3], -10.0);
    let text = ok(&lipvol(&[
        "info",
        s(&dir),
        "--series",
        "1.2.826.0.1.3680043.8.498.100",
    ]))
    .stdout
    .clone();
    let text = String::from_utf8(text).unwrap();
    assert!(text.contains("LPS") && text.contains("affine"), "{text}");
    // A VTK array chosen by name.
    let w = info_args(&[s(&fixture("vti/two_arrays.vti")), "--array", "v"]);
    assert_eq!(w["dtype"], "float32");
}

fn info_args(args: &[&str]) -> serde_json::Value {
    let mut a = vec!["info", "--json"];
    a.extend_from_slice(args);
    serde_json::from_slice(&ok(&lipvol(&a)).stdout).unwrap()
}

#[test]
fn bad_vti_tiff_and_dicom_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let put = |name: &str, bytes: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let vti = std::fs::read(fixture("vti/binary_zlib.vti")).unwrap();
    refused(&put("cut.vti", &vti[..vti.len() / 2]), &["XML"]);
    let text = String::from_utf8(vti.clone()).unwrap();
    refused(
        &put(
            "lz4.vti",
            text.replace("vtkZLibDataCompressor", "vtkLZ4DataCompressor")
                .as_bytes(),
        ),
        &["vtkLZ4DataCompressor"],
    );
    let tif = std::fs::read(fixture("tiff/stack_zlib_f32.tif")).unwrap();
    refused(&put("cut.tif", &tif[..tif.len() - 200]), &["TIFF"]);
    refused(&put("head.tif", &tif[..8]), &["TIFF"]);
    let dcm = std::fs::read(fixture("dicom/series/a.dcm")).unwrap();
    refused(&put("cut.dcm", &dcm[..300]), &["DICOM"]);
    refused(&fixture("dicom/jpeg2000.dcm"), &["JPEG 2000"]);
    refused(&fixture("dicom/series"), &["2 series", "--series"]);
    // A DICOM series with a missing slice.
    let gap = dir.path().join("gap");
    std::fs::create_dir(&gap).unwrap();
    for f in ["a.dcm", "b.dcm", "d.dcm"] {
        std::fs::copy(fixture("dicom/series").join(f), gap.join(f)).unwrap();
    }
    refused(&gap, &["uneven slice spacing"]);
    // A TIFF pattern that names no file.
    refused(&dir.path().join("none*.tif"), &["0 TIFF slice file(s)"]);
}
