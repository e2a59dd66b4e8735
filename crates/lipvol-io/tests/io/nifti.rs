//! NIfTI-1/2: headers built byte by byte from the standard's layout (not by lipvol's writer),
//! the sform/qform rules, scaling, pairs, gzip, refusals, and round trips of the writer.

use std::io::Write;

use flate2::Compression;
use flate2::write::GzEncoder;
use lipvol::DType;
use lipvol_io::{Format, IoError, ReadOptions, read_volume, write_nifti};

use crate::common::*;

/// A NIfTI-1 header (348 bytes) + 4 extension bytes for a 3x2x2 volume of `datatype`.
struct N1 {
    b: Vec<u8>,
}

impl N1 {
    fn new(datatype: i16, bitpix: i16, dims: [i16; 3]) -> N1 {
        let mut n = N1 { b: vec![0; 352] };
        n.i32(0, 348);
        n.i16(40, 3);
        for (i, d) in dims.iter().enumerate() {
            n.i16(42 + 2 * i, *d);
        }
        n.i16(70, datatype);
        n.i16(72, bitpix);
        for i in 0..8 {
            n.f32(76 + 4 * i, 1.0);
        }
        n.f32(108, 352.0);
        n.b[344..348].copy_from_slice(b"n+1\0");
        n
    }
    fn i16(&mut self, o: usize, v: i16) {
        self.b[o..o + 2].copy_from_slice(&v.to_le_bytes());
    }
    fn i32(&mut self, o: usize, v: i32) {
        self.b[o..o + 4].copy_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, o: usize, v: f32) {
        self.b[o..o + 4].copy_from_slice(&v.to_le_bytes());
    }
    fn srow(&mut self, rows: [[f32; 4]; 3]) {
        self.i16(254, 2);
        for (r, row) in rows.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                self.f32(280 + 16 * r + 4 * c, *v);
            }
        }
    }
    fn with_data(mut self, data: &[u8]) -> Vec<u8> {
        self.b.extend_from_slice(data);
        self.b
    }
}

fn gz(bytes: &[u8]) -> Vec<u8> {
    let mut e = GzEncoder::new(Vec::new(), Compression::default());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

fn opts() -> ReadOptions {
    ReadOptions::default()
}

#[test]
fn sform_wins_over_qform_and_gives_the_affine() {
    let t = TempDir::new("nii-sform");
    let mut h = N1::new(2, 8, [3, 2, 2]);
    // A qform (90 degrees about z) that must lose to the sform.
    h.i16(252, 1);
    h.f32(264, std::f32::consts::FRAC_1_SQRT_2);
    h.srow([
        [0.0, -2.0, 0.0, 10.0],
        [1.5, 0.0, 0.0, -5.0],
        [0.0, 0.0, 3.0, 7.0],
    ]);
    let data: Vec<u8> = (0..12).collect();
    let p = t.write("s.nii", &h.with_data(&data));
    let r = read_volume(&p, &opts()).unwrap();
    assert_eq!(r.format, "nifti");
    assert_eq!(r.frame, Some("RAS"));
    assert_eq!(r.volume.dtype(), DType::U8);
    assert_eq!(
        values(&r.volume),
        (0..12).map(f64::from).collect::<Vec<_>>()
    );
    let g = r.volume.grid();
    assert_eq!(g.spacing, [1.5, 2.0, 3.0]);
    assert_eq!(g.index_to_world([1.0, 1.0, 1.0]), [8.0, -3.5, 10.0]);
    assert!(!g.is_axis_aligned());
}

#[test]
fn qform_quaternion_and_qfac() {
    let t = TempDir::new("nii-qform");
    let mut h = N1::new(4, 16, [3, 2, 2]);
    // 90 degrees about z: b = c = 0, d = sin(45 deg); qfac -1 flips the third axis.
    h.i16(252, 1);
    h.f32(264, std::f32::consts::FRAC_1_SQRT_2);
    h.f32(268, 1.0);
    h.f32(272, 2.0);
    h.f32(276, 3.0);
    h.f32(76, -1.0);
    h.f32(80, 0.5);
    h.f32(84, 2.0);
    h.f32(88, 4.0);
    let data = encode_all(DType::I16, &[-3.0; 12], false);
    let p = t.write("q.nii", &h.with_data(&data));
    let r = read_volume(&p, &opts()).unwrap();
    let g = r.volume.grid();
    assert_eq!(r.volume.dtype(), DType::I16);
    for (a, b) in g.spacing.iter().zip([0.5, 2.0, 4.0]) {
        assert!((a - b).abs() < 1e-6);
    }
    // Axis i goes along +y, j along -x, k along -z.
    let w = g.index_to_world([1.0, 1.0, 1.0]);
    for (a, b) in w.iter().zip([1.0 - 2.0, 2.0 + 0.5, 3.0 - 4.0]) {
        assert!((a - b).abs() < 1e-5, "{w:?}");
    }
}

#[test]
fn no_codes_means_pixdim_alone_and_scaling_makes_float32() {
    let t = TempDir::new("nii-scale");
    let mut h = N1::new(512, 16, [3, 2, 2]);
    h.f32(80, 0.7);
    h.f32(112, 2.0);
    h.f32(116, -1.0);
    let data = encode_all(DType::U16, &[5.0; 12], false);
    let p = t.write("sc.nii", &h.with_data(&data));
    let r = read_volume(&p, &opts()).unwrap();
    assert_eq!(r.frame, None);
    assert_eq!(r.volume.dtype(), DType::F32);
    assert_eq!(r.rescale, Some((2.0, -1.0)));
    assert!(values(&r.volume).iter().all(|&v| v == 9.0));
    assert!((r.volume.grid().spacing[0] - 0.7).abs() < 1e-6);
    // Slope 0 means no scaling; slope 1 and intercept 0 keep the stored type.
    for (slope, inter) in [(0.0f32, 5.0f32), (1.0, 0.0)] {
        let mut h = N1::new(512, 16, [3, 2, 2]);
        h.f32(112, slope);
        h.f32(116, inter);
        let p = t.write("id.nii", &h.with_data(&data));
        let r = read_volume(&p, &opts()).unwrap();
        assert_eq!(r.volume.dtype(), DType::U16);
        assert_eq!(r.rescale, None);
    }
}

#[test]
fn pairs_gzip_big_endian_and_nifti2() {
    let t = TempDir::new("nii-pairs");
    let data: Vec<u8> = (0..12).collect();
    // .hdr/.img pair: vox_offset 0, "ni1" magic.
    let mut h = N1::new(2, 8, [3, 2, 2]);
    h.f32(108, 0.0);
    h.b[344..348].copy_from_slice(b"ni1\0");
    h.b.truncate(348);
    t.write("pair.hdr", &h.b);
    t.write("pair.img", &data);
    for name in ["pair.hdr", "pair.img"] {
        let r = read_volume(t.path(name), &opts()).unwrap();
        assert_eq!(
            values(&r.volume),
            (0..12).map(f64::from).collect::<Vec<_>>()
        );
    }
    // .nii.gz.
    let p = t.write("z.nii.gz", &gz(&N1::new(2, 8, [3, 2, 2]).with_data(&data)));
    assert_eq!(Format::from_extension(&p), Some(Format::Nifti));
    assert_eq!(values(&read_volume(&p, &opts()).unwrap().volume).len(), 12);
    // Big-endian NIfTI-1: every field swapped.
    let mut be = vec![0u8; 352];
    let put = |b: &mut Vec<u8>, o: usize, v: &[u8]| b[o..o + v.len()].copy_from_slice(v);
    put(&mut be, 0, &348i32.to_be_bytes());
    for (i, d) in [3i16, 3, 2, 2, 1, 1, 1, 1].iter().enumerate() {
        put(&mut be, 40 + 2 * i, &d.to_be_bytes());
    }
    put(&mut be, 70, &512i16.to_be_bytes());
    put(&mut be, 72, &16i16.to_be_bytes());
    put(&mut be, 108, &352f32.to_be_bytes());
    put(&mut be, 344, b"n+1\0");
    be.extend(encode_all(
        DType::U16,
        &(0..12).map(f64::from).collect::<Vec<_>>(),
        true,
    ));
    let p = t.write("be.nii", &be);
    assert_eq!(
        values(&read_volume(&p, &opts()).unwrap().volume),
        (0..12).map(f64::from).collect::<Vec<_>>()
    );
    // NIfTI-2 (540 bytes, 64-bit fields).
    let mut n2 = vec![0u8; 544];
    put(&mut n2, 0, &540i32.to_le_bytes());
    put(&mut n2, 4, b"n+2\0\r\n\x1a\n");
    put(&mut n2, 12, &16i16.to_le_bytes());
    put(&mut n2, 14, &32i16.to_le_bytes());
    for (i, d) in [3i64, 3, 2, 2, 1, 1, 1, 1].iter().enumerate() {
        put(&mut n2, 16 + 8 * i, &d.to_le_bytes());
    }
    for i in 0..8 {
        put(&mut n2, 104 + 8 * i, &2f64.to_le_bytes());
    }
    put(&mut n2, 168, &544i64.to_le_bytes());
    n2.extend(encode_all(DType::F32, &[0.25; 12], false));
    let p = t.write("v2.nii", &n2);
    let r = read_volume(&p, &opts()).unwrap();
    assert_eq!(r.volume.grid().spacing, [2.0; 3]);
    assert!(values(&r.volume).iter().all(|&v| v == 0.25));
}

#[test]
fn refusals_name_the_file_and_the_problem() {
    let t = TempDir::new("nii-bad");
    let data: Vec<u8> = (0..12).collect();
    let good = N1::new(2, 8, [3, 2, 2]).with_data(&data);
    let mut cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("short.nii", good[..200].to_vec(), "cut off"),
        ("trunc.nii", good[..360].to_vec(), "holds"),
        (
            "size.nii",
            {
                let mut b = good.clone();
                b[0] = 0;
                b
            },
            "sizeof_hdr",
        ),
    ];
    let mut cplx = N1::new(32, 64, [3, 2, 2]);
    cplx.f32(108, 352.0);
    cases.push(("complex.nii", cplx.with_data(&[0; 96]), "complex64"));
    let mut four = N1::new(2, 8, [3, 2, 2]);
    four.i16(40, 4);
    four.i16(48, 5);
    cases.push(("4d.nii", four.with_data(&[0; 60]), "4"));
    let mut huge = N1::new(2, 8, [32767, 32767, 32767]);
    huge.i16(40, 3);
    cases.push(("huge.nii", huge.with_data(&[0; 8]), "bytes"));
    let mut cut = gz(&good);
    cut.truncate(cut.len() - 4);
    cases.push(("cut.nii.gz", cut, "cut off"));
    let mut crc = gz(&good);
    let n = crc.len();
    crc[n - 8] ^= 0xff;
    cases.push(("crc.nii.gz", crc, "corrupt"));
    for (name, bytes, word) in cases {
        let p = t.write(name, &bytes);
        let o = ReadOptions {
            max_bytes: 1 << 30,
            ..opts()
        };
        let e = read_volume(&p, &o).unwrap_err();
        names_file(&e, &p);
        assert!(e.is_input_error(), "{name}: {e}");
        assert!(e.to_string().contains(word), "{name}: {e}");
    }
    // A .hdr without its .img.
    let mut h = N1::new(2, 8, [3, 2, 2]);
    h.f32(108, 0.0);
    h.b.truncate(348);
    let p = t.write("lonely.hdr", &h.b);
    assert!(matches!(
        read_volume(&p, &opts()).unwrap_err(),
        IoError::MissingDataFile { .. }
    ));
}

#[test]
fn writer_round_trips_type_spacing_and_affine() {
    let t = TempDir::new("nii-write");
    for d in DType::ALL {
        let v = test_volume(d, [5, 4, 3], [0.5, 1.25, 2.0], [1.0, -2.0, 3.5]);
        let rot = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        let g = v.grid().with_direction(rot).unwrap();
        let v = lipvol::with_volume!(&v, v => lipvol::Volume::new(g, v.samples().to_vec()).unwrap().into());
        for name in ["w.nii", "w.nii.gz"] {
            let p = t.path(name);
            write_nifti(&p, &v, Some("RAS")).unwrap();
            let r = read_volume(&p, &opts()).unwrap();
            assert_eq!(r.volume.dtype(), d);
            assert_eq!(values(&r.volume), values(&v));
            let (a, b) = (r.volume.grid().affine(), v.grid().affine());
            for row in 0..3 {
                for c in 0..4 {
                    assert!(
                        (a[row][c] - b[row][c]).abs() < 1e-6,
                        "{d} {name}: {a:?} vs {b:?}"
                    );
                }
            }
        }
    }
    // An LPS volume is written in RAS: x and y negated.
    let v = test_volume(DType::U8, [3, 3, 3], [1.0; 3], [4.0, 5.0, 6.0]);
    let p = t.path("lps.nii");
    write_nifti(&p, &v, Some("LPS")).unwrap();
    let r = read_volume(&p, &opts()).unwrap();
    assert_eq!(
        r.volume.grid().index_to_world([1.0, 1.0, 1.0]),
        [-5.0, -6.0, 7.0]
    );
    assert_eq!(t.entries(), vec!["lps.nii", "w.nii", "w.nii.gz"]);
}
