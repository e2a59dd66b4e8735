//! Saved hierarchies (`hierarchy/file.rs`): a loaded index equals the built hierarchy node
//! for node and renders the same image; damaged, cut, foreign and stale indexes are refused
//! with a message saying which.

use lipvol::hierarchy::{Hierarchy, samples_checksum};
use lipvol::render::render;
use lipvol::{
    AnyVolume, Camera, Control, DType, Grid, Method, Projection, Scene, Shading, Volume, Voxel,
};

/// A wavy field of type `d` on an awkward grid (sizes that are not powers of two).
fn field(d: DType, dims: [usize; 3], spacing: [f64; 3]) -> AnyVolume {
    let g = Grid::new(dims, spacing, [0.5, -1.0, 2.0]).unwrap();
    let f = |n: usize| {
        let (i, j, k) = (
            n % dims[0],
            (n / dims[0]) % dims[1],
            n / (dims[0] * dims[1]),
        );
        let (x, y, z) = (i as f64 - 9.2, j as f64 - 7.7, k as f64 - 6.1);
        (x * x + y * y + z * z).sqrt() * 4.0 + (i as f64 * 0.7).sin() * 3.0
    };
    macro_rules! typed {
        ($t:ty) => {
            Volume::new(
                g,
                (0..g.sample_count())
                    .map(|n| <$t as Voxel>::from_f64(f(n)))
                    .collect::<Vec<$t>>(),
            )
            .unwrap()
            .into()
        };
    }
    match d {
        DType::U8 => typed!(u8),
        DType::I8 => typed!(i8),
        DType::U16 => typed!(u16),
        DType::I16 => typed!(i16),
        DType::U32 => typed!(u32),
        DType::I32 => typed!(i32),
        DType::F32 => typed!(f32),
        DType::F64 => typed!(f64),
    }
}

const DIMS: [usize; 3] = [21, 18, 13];

fn image(scene: &Scene, iso: f64) -> (Vec<u8>, Vec<u32>) {
    let p = scene.prepare(Method::DEFAULT, iso).unwrap();
    let cam = Camera::orbit(
        scene.grid(),
        40.0,
        25.0,
        None,
        Projection::Perspective { fov_deg: 30.0 },
    )
    .unwrap();
    let f = render(&p, &cam, 40, 32, &Shading::default(), &Control::default()).unwrap();
    (f.rgba, f.depth.iter().map(|d| d.to_bits()).collect())
}

fn assert_same(a: &Hierarchy, b: &Hierarchy) {
    assert_eq!(a.cell_dims, b.cell_dims);
    assert_eq!(a.levels.len(), b.levels.len());
    assert_eq!(a.root, b.root);
    for (la, lb) in a.levels.iter().zip(&b.levels) {
        assert_eq!((la.shift, la.dims), (lb.shift, lb.dims));
        for i in 0..la.len() {
            assert_eq!(
                la.node_at(i),
                lb.node_at(i),
                "level shift {} node {i}",
                la.shift
            );
            assert_eq!(la.range(i), lb.range(i));
            assert_eq!(la.iso(i).to_bits(), lb.iso(i).to_bits());
        }
    }
}

#[test]
fn a_loaded_index_is_the_built_hierarchy_and_renders_the_same_image() {
    for d in DType::ALL {
        let v = field(d, DIMS, [1.0, 0.8, 1.3]);
        let built = Scene::new(v.clone()).unwrap();
        let bytes = built.hierarchy().to_index_bytes(&v);
        let loaded = Hierarchy::from_index_bytes(&bytes, &v).unwrap();
        assert_same(built.hierarchy(), &loaded);
        // Writing the loaded one again gives the same file.
        assert_eq!(loaded.to_index_bytes(&v), bytes, "{d}");
        let scene = Scene::with_hierarchy(v.clone(), loaded).unwrap();
        for iso in [20.0, 37.5] {
            let a = image(&built, iso);
            let b = image(&scene, iso);
            assert!(
                a.1.iter().any(|&t| t != f32::INFINITY.to_bits()),
                "{d} hits"
            );
            assert_eq!(a, b, "{d} at {iso}");
        }
    }
}

fn refused(bytes: &[u8], v: &AnyVolume, needle: &str) {
    let e = Hierarchy::from_index_bytes(bytes, v)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a usable hierarchy index"), "{e}");
    assert!(e.contains(needle), "expected {needle:?} in: {e}");
}

#[test]
fn damaged_cut_foreign_and_stale_indexes_are_refused() {
    let v = field(DType::U16, DIMS, [1.0, 0.8, 1.3]);
    let scene = Scene::new(v.clone()).unwrap();
    let bytes = scene.hierarchy().to_index_bytes(&v);

    // Every cut, from nothing to one byte short.
    for n in [0, 4, 8, 11, 12, 40, bytes.len() / 2, bytes.len() - 1] {
        assert!(
            Hierarchy::from_index_bytes(&bytes[..n], &v).is_err(),
            "cut at {n}"
        );
    }
    refused(&bytes[..bytes.len() - 1], &v, "checksum does not match");
    refused(
        b"NRRD0004\ntype: uint8\n",
        &v,
        "does not start with a lipvol index",
    );
    // One flipped byte anywhere in the body or trailer.
    for at in [12, 60, bytes.len() / 2, bytes.len() - 3] {
        let mut b = bytes.clone();
        b[at] ^= 0x10;
        refused(&b, &v, "checksum does not match");
    }
    // Another version.
    let mut b = bytes.clone();
    b[8] = 9;
    refused(&b, &v, "version 9");

    // Other samples: a different type, dimensions, spacing, or one sample changed.
    refused(
        &bytes,
        &field(DType::I16, DIMS, [1.0, 0.8, 1.3]),
        "21x18x13 uint16",
    );
    refused(
        &bytes,
        &field(DType::U16, [21, 18, 14], [1.0, 0.8, 1.3]),
        "21x18x14",
    );
    refused(&bytes, &field(DType::U16, DIMS, [1.0, 0.8, 1.5]), "spacing");
    let changed = {
        let mut s: Vec<u16> = match &v {
            AnyVolume::U16(x) => x.samples().to_vec(),
            _ => unreachable!(),
        };
        s[1234] ^= 1;
        AnyVolume::U16(Volume::new(*v.grid(), s).unwrap())
    };
    assert_ne!(samples_checksum(&changed), samples_checksum(&v));
    refused(&bytes, &changed, "samples changed");
}

#[test]
fn the_checksum_is_the_samples_not_their_storage() {
    // Same samples, fresh allocation: same checksum; known value pins the definition
    // (xxh3-64 of the one chunk digest of the little-endian bytes).
    let v = field(DType::F32, DIMS, [1.0; 3]);
    let copy = v.replace_non_finite(0.0);
    assert_eq!(samples_checksum(&v), samples_checksum(&copy));
    let tiny = AnyVolume::U8(
        Volume::new(
            Grid::new([2, 2, 2], [1.0; 3], [0.0; 3]).unwrap(),
            (0..8).collect(),
        )
        .unwrap(),
    );
    let inner = xxh3(&[0, 1, 2, 3, 4, 5, 6, 7]);
    assert_eq!(samples_checksum(&tiny), xxh3(&inner.to_le_bytes()));
}

/// An independent xxh3-64 for inputs of at most 16 bytes, from the published algorithm
/// (XXH3_len_1to3 / 4to8 / 9to16 with the default secret and seed 0), so the checksum's
/// definition is checked against the specification rather than the crate that computes it.
fn xxh3(input: &[u8]) -> u64 {
    const SECRET: [u8; 64] = [
        0xb8, 0xfe, 0x6c, 0x39, 0x23, 0xa4, 0x4b, 0xbe, 0x7c, 0x01, 0x81, 0x2c, 0xf7, 0x21, 0xad,
        0x1c, 0xde, 0xd4, 0x6d, 0xe9, 0x83, 0x90, 0x97, 0xdb, 0x72, 0x40, 0xa4, 0xa4, 0xb7, 0xb3,
        0x67, 0x1f, 0xcb, 0x79, 0xe6, 0x4e, 0xcc, 0xc0, 0xe5, 0x78, 0x82, 0x5a, 0xd0, 0x7d, 0xcc,
        0xff, 0x72, 0x21, 0xb8, 0x08, 0x46, 0x74, 0xf7, 0x43, 0x24, 0x8e, 0xe0, 0x35, 0x90, 0xe6,
        0x81, 0x3a, 0x26, 0x4c,
    ];
    let r64 = |i: usize| u64::from_le_bytes(SECRET[i..i + 8].try_into().unwrap());
    let in64 = |i: usize| u64::from_le_bytes(input[i..i + 8].try_into().unwrap());
    let avalanche = |mut h: u64| {
        h ^= h >> 37;
        h = h.wrapping_mul(0x165667919E3779F9);
        h ^ (h >> 32)
    };
    let len = input.len() as u64;
    match input.len() {
        9..=16 => {
            let lo_key = r64(24) ^ r64(32);
            let hi_key = r64(40) ^ r64(48);
            let lo = in64(0) ^ lo_key;
            let hi = in64(input.len() - 8) ^ hi_key;
            let m = (lo as u128).wrapping_mul(hi as u128);
            let fold = (m as u64) ^ ((m >> 64) as u64);
            avalanche(
                len.wrapping_add(lo.swap_bytes())
                    .wrapping_add(hi)
                    .wrapping_add(fold),
            )
        }
        4..=8 => {
            let in32 = |i: usize| u32::from_le_bytes(input[i..i + 4].try_into().unwrap()) as u64;
            let (i1, i2) = (in32(0), in32(input.len() - 4));
            let key = r64(8) ^ r64(16);
            let combined = i2.wrapping_add(i1 << 32);
            let mut x = combined ^ key;
            x ^= x.rotate_left(49) ^ x.rotate_left(24);
            x = x.wrapping_mul(0x9FB21C651E98DF25);
            x ^= (x >> 35).wrapping_add(len);
            x = x.wrapping_mul(0x9FB21C651E98DF25);
            x ^ (x >> 28)
        }
        n => unimplemented!("only inputs of 4 to 16 bytes are needed here, not {n}"),
    }
}
