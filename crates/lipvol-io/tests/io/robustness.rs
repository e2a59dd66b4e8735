//! No input makes a reader panic: every truncation and many byte mutations of valid files
//! give either a volume or an error naming the file.

use lipvol::DType;
use lipvol_io::{ReadOptions, read_npy_array_f64, read_volume, write_npy_f32, write_nrrd};

use crate::common::*;

fn limited() -> ReadOptions {
    ReadOptions {
        max_bytes: 1 << 20,
        ..ReadOptions::default()
    }
}

fn try_all_variants(t: &TempDir, name: &str, good: &[u8], header_len: usize) {
    let p = t.path(name);
    let check = |bytes: &[u8]| {
        std::fs::write(&p, bytes).unwrap();
        if let Err(e) = read_volume(&p, &limited()) {
            assert!(e.to_string().starts_with(&p.display().to_string()), "{e}");
        }
        if name.ends_with(".npy") {
            let _ = read_npy_array_f64(&p);
        }
    };
    for len in 0..good.len() {
        check(&good[..len]);
    }
    for pos in 0..header_len.min(good.len()) {
        for b in [
            0u8,
            b' ',
            b'\n',
            b'9',
            b'-',
            b'(',
            b',',
            b'%',
            0xFF,
            good[pos] ^ 0x20,
        ] {
            let mut m = good.to_vec();
            m[pos] = b;
            check(&m);
        }
    }
}

#[test]
fn nrrd_variants_never_panic() {
    let t = TempDir::new("robust-nrrd");
    let v = test_volume(DType::I16, [3, 2, 2], [1.0, 2.0, 3.0], [1.0, 0.0, 0.0]);
    for gzip in [false, true] {
        let p = t.path("good.nrrd");
        write_nrrd(&p, &v, gzip).unwrap();
        let good = std::fs::read(&p).unwrap();
        let header_len = good.windows(2).position(|w| w == b"\n\n").unwrap() + 2;
        try_all_variants(&t, "m.nrrd", &good, header_len);
    }
    let nhdr = b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspace directions: (1,0,0) (0,1,0) (0,0,1)\nencoding: raw\ndata file: f%02d.raw 1 2 1\n";
    t.write("f01.raw", &[1; 4]);
    t.write("f02.raw", &[2; 4]);
    try_all_variants(&t, "m.nhdr", nhdr, nhdr.len());
}

#[test]
fn npy_variants_never_panic() {
    let t = TempDir::new("robust-npy");
    let p = t.path("good.npy");
    write_npy_f32(&p, &[2, 2, 3], &[1.5; 12]).unwrap();
    let good = std::fs::read(&p).unwrap();
    try_all_variants(&t, "m.npy", &good, 128);
    let fortran = npy_bytes(">i2", true, "(2, 2, 3)", &[7; 24]);
    try_all_variants(&t, "f.npy", &fortran, 128);
}
