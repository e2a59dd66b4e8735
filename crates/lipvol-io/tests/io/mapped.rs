//! Memory-mapped opens (`ReadOptions::mmap`): the same samples and the same image as a read,
//! for every format that stores raw native samples; truncated files refused at open; maps
//! declined (and said so) where the bytes are not native samples.

use std::path::Path;

use lipvol::render::render;
use lipvol::{AnyVolume, Camera, Control, DType, Grid, Method, Projection, Scene, Shading};
use lipvol_io::{
    IoError, RawOptions, ReadOptions, ReadVolume, read_volume, write_metaimage, write_nifti,
    write_nrrd,
};

use crate::common::*;

const DIMS: [usize; 3] = [23, 17, 19];

/// A ball-like field of type `d` (distance from an off-centre point, scaled to the type's
/// range), so a render has a real surface.
fn ball(d: DType) -> AnyVolume {
    ball_at(d, [-3.0, 2.0, 1.0])
}

/// [`ball`] with its first sample at `origin`.
fn ball_at(d: DType, origin: [f64; 3]) -> AnyVolume {
    let g = Grid::new(DIMS, [1.0, 1.5, 0.75], origin).unwrap();
    let f = move |i: usize, j: usize, k: usize| {
        let (x, y, z) = (i as f64 - 10.3, j as f64 - 8.1, k as f64 - 9.7);
        (x * x + y * y + z * z).sqrt()
    };
    let n = g.sample_count();
    let mut vals = Vec::with_capacity(n);
    for k in 0..DIMS[2] {
        for j in 0..DIMS[1] {
            for i in 0..DIMS[0] {
                vals.push(f(i, j, k));
            }
        }
    }
    let scale = if d.is_float() { 1.0 } else { 7.0 };
    macro_rules! typed {
        ($t:ty) => {
            lipvol::Volume::new(
                g,
                vals.iter()
                    .map(|&v| <$t as lipvol::Voxel>::from_f64(v * scale))
                    .collect(),
            )
            .unwrap()
            .into()
        };
    }
    match d {
        DType::U8 => typed!(u8),
        DType::U16 => typed!(u16),
        DType::I16 => typed!(i16),
        DType::F32 => typed!(f32),
        DType::F64 => typed!(f64),
        _ => unreachable!("not used here"),
    }
}

fn mapped() -> ReadOptions {
    ReadOptions {
        mmap: true,
        ..ReadOptions::default()
    }
}

fn is_mapped(r: &ReadVolume) -> bool {
    r.notes
        .iter()
        .any(|n| n.starts_with("samples memory-mapped"))
}

fn declined(r: &ReadVolume) -> Option<&String> {
    r.notes.iter().find(|n| n.starts_with("not memory-mapped"))
}

/// The little-endian bytes of the samples, x fastest.
fn raw_bytes(v: &AnyVolume, d: DType) -> Vec<u8> {
    encode_all(d, &values(v), false)
}

/// Renders the volume's iso-surface at `iso` with the default method: (rgba, depth).
fn image(v: &AnyVolume, iso: f64) -> (Vec<u8>, Vec<u32>) {
    let scene = Scene::new(v.clone()).unwrap();
    let p = scene.prepare(Method::DEFAULT, iso).unwrap();
    let cam = Camera::orbit(
        v.grid(),
        30.0,
        20.0,
        None,
        Projection::Perspective { fov_deg: 30.0 },
    )
    .unwrap();
    let f = render(&p, &cam, 48, 40, &Shading::default(), &Control::default()).unwrap();
    let depth_bits = f.depth.iter().map(|d| d.to_bits()).collect();
    (f.rgba, depth_bits)
}

/// Opens `path` read and mapped: identical samples, grid, and image; returns the mapped open.
fn same_as_read(path: &Path, opts: &ReadOptions, iso: f64) -> ReadVolume {
    let read = read_volume(
        path,
        &ReadOptions {
            mmap: false,
            ..opts.clone()
        },
    )
    .unwrap();
    let map = read_volume(
        path,
        &ReadOptions {
            mmap: true,
            ..opts.clone()
        },
    )
    .unwrap();
    assert!(!is_mapped(&read), "{:?}", read.notes);
    assert_eq!(read.volume.grid(), map.volume.grid());
    assert_eq!(read.volume.dtype(), map.volume.dtype());
    assert_eq!(
        values(&read.volume),
        values(&map.volume),
        "{}",
        path.display()
    );
    let (rgba_r, depth_r) = image(&read.volume, iso);
    let (rgba_m, depth_m) = image(&map.volume, iso);
    assert!(
        depth_r.iter().any(|&d| d != f32::INFINITY.to_bits()),
        "the render hits"
    );
    assert_eq!(depth_r, depth_m, "{}", path.display());
    assert_eq!(rgba_r, rgba_m, "{}", path.display());
    map
}

#[test]
fn mapped_opens_render_bit_for_bit_as_reads() {
    let t = TempDir::new("mapped");
    for d in [DType::U8, DType::U16, DType::F32, DType::F64] {
        let v = ball(d);
        let iso = if d.is_float() { 6.0 } else { 42.0 };
        let name = d.name();

        // lipvol's attached NRRD and MetaImage headers are padded so that the samples start
        // aligned (`writers_align_the_samples` varies the header's length). A detached
        // NRRD's data file starts at byte 0.
        let p = t.path(&format!("{name}.nrrd"));
        write_nrrd(&p, &v, false).unwrap();
        assert!(is_mapped(&same_as_read(&p, &mapped(), iso)), "{name} nrrd");
        let data = t.path(&format!("{name}.data"));
        std::fs::write(&data, raw_bytes(&v, d)).unwrap();
        let nhdr = format!(
            "NRRD0004\ntype: {}\ndimension: 3\nsizes: 23 17 19\nspacings: 1 1.5 0.75\n\
             space origin: (-3,2,1)\nendian: little\nencoding: raw\ndata file: {name}.data\n\n",
            d.name()
        );
        let p = t.write(&format!("{name}.nhdr"), nhdr.as_bytes());
        let r = same_as_read(&p, &mapped(), iso);
        assert!(is_mapped(&r), "{name} nhdr {:?}", r.notes);

        let p = t.path(&format!("{name}.npy"));
        lipvol_io::npy::write_volume(&p, &v, None).unwrap();
        assert!(is_mapped(&same_as_read(&p, &mapped(), iso)), "{name} npy");

        let p = t.path(&format!("{name}.nii"));
        write_nifti(&p, &v, None).unwrap();
        assert!(is_mapped(&same_as_read(&p, &mapped(), iso)), "{name} nii");

        let p = t.path(&format!("{name}.mha"));
        write_metaimage(&p, &v, None).unwrap();
        assert!(is_mapped(&same_as_read(&p, &mapped(), iso)), "{name} mha");

        let p = t.path(&format!("{name}.raw"));
        std::fs::write(&p, raw_bytes(&v, d)).unwrap();
        let raw = ReadOptions {
            raw: Some(RawOptions::new(DIMS, d)),
            spacing: Some([1.0, 1.5, 0.75]),
            ..mapped()
        };
        assert!(is_mapped(&same_as_read(&p, &raw, iso)), "{name} raw");
    }
}

/// Whatever the header's length (the origin's digits change it byte by byte), the samples
/// of lipvol's uncompressed NRRD and MetaImage files start at a multiple of 8 and the file
/// maps in place (unpadded, some of these headers would leave wide samples unaligned).
#[test]
fn writers_align_the_samples() {
    let t = TempDir::new("align");
    for (i, x) in [0.0, 1.0, -3.5, 0.25, 12.125, -0.0625, 1e-7, 123456.75]
        .into_iter()
        .enumerate()
    {
        for d in [DType::U16, DType::F32, DType::F64] {
            let v = ball_at(d, [x, 0.0, 0.0]);
            let p = t.path(&format!("{i}-{}.nrrd", d.name()));
            write_nrrd(&p, &v, false).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            let header = bytes.len() - DIMS.iter().product::<usize>() * d.size();
            assert_eq!(header % 8, 0, "{} header of {header} bytes", p.display());
            let r = read_volume(&p, &mapped()).unwrap();
            assert!(is_mapped(&r), "{}: {:?}", p.display(), r.notes);
            assert_eq!(r.volume.grid().origin, [x, 0.0, 0.0]);

            let p = t.path(&format!("{i}-{}.mha", d.name()));
            write_metaimage(&p, &v, None).unwrap();
            let r = read_volume(&p, &mapped()).unwrap();
            assert!(is_mapped(&r), "{}: {:?}", p.display(), r.notes);
            assert_eq!(r.volume.grid().origin, [x, 0.0, 0.0]);
            assert_eq!(r.volume.grid().spacing, [1.0, 1.5, 0.75]);
        }
    }
}

#[test]
fn truncated_files_are_refused_at_open() {
    let t = TempDir::new("mapped-cut");
    let v = ball(DType::U16);
    let p = t.path("cut.npy");
    lipvol_io::npy::write_volume(&p, &v, None).unwrap();
    let len = std::fs::metadata(&p).unwrap().len();
    let f = std::fs::OpenOptions::new().write(true).open(&p).unwrap();
    f.set_len(len - 3).unwrap();
    drop(f);
    let e = read_volume(&p, &mapped()).unwrap_err();
    names_file(&e, &p);
    assert!(matches!(e, IoError::DataSize { .. }), "{e}");

    let p = t.path("cut.raw");
    std::fs::write(&p, vec![0u8; 2 * 23 * 17 * 19 - 1]).unwrap();
    let raw = ReadOptions {
        raw: Some(RawOptions::new(DIMS, DType::U16)),
        ..mapped()
    };
    let e = read_volume(&p, &raw).unwrap_err();
    names_file(&e, &p);
    assert!(e.to_string().contains("bytes"), "{e}");

    let p = t.path("cut.nrrd");
    write_nrrd(&p, &v, false).unwrap();
    let len = std::fs::metadata(&p).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&p)
        .unwrap()
        .set_len(len - 100)
        .unwrap();
    let e = read_volume(&p, &mapped()).unwrap_err();
    names_file(&e, &p);
    assert!(matches!(e, IoError::DataSize { .. }), "{e}");
}

#[test]
fn maps_are_declined_where_the_bytes_are_not_native_samples() {
    let t = TempDir::new("mapped-declined");
    let v = ball(DType::U16);
    let vals = values(&v);

    // Big-endian samples: swapped on reading.
    let p = t.write(
        "big.npy",
        &npy_bytes(
            ">u2",
            false,
            "(19, 17, 23)",
            &encode_all(DType::U16, &vals, true),
        ),
    );
    let r = read_volume(&p, &mapped()).unwrap();
    assert!(
        declined(&r).unwrap().contains("big-endian"),
        "{:?}",
        r.notes
    );
    assert_eq!(values(&r.volume), vals);

    // An odd header skip leaves u16 samples unaligned.
    let mut bytes = vec![7u8];
    bytes.extend(encode_all(DType::U16, &vals, false));
    let p = t.write("odd.raw", &bytes);
    let raw = RawOptions {
        header_skip: 1,
        ..RawOptions::new(DIMS, DType::U16)
    };
    let opts = ReadOptions {
        raw: Some(raw),
        ..mapped()
    };
    let r = read_volume(&p, &opts).unwrap();
    assert!(declined(&r).unwrap().contains("alignment"), "{:?}", r.notes);
    assert_eq!(values(&r.volume), vals);

    // gzip data: decoded, and then held to the memory limit again.
    let p = t.path("z.nrrd");
    write_nrrd(&p, &v, true).unwrap();
    let r = read_volume(&p, &mapped()).unwrap();
    assert!(
        declined(&r).unwrap().contains("raw-encoded"),
        "{:?}",
        r.notes
    );
    assert_eq!(values(&r.volume), vals);
    let small = ReadOptions {
        max_bytes: 1000,
        ..mapped()
    };
    let e = read_volume(&p, &small).unwrap_err();
    assert!(matches!(e, IoError::TooLarge { .. }), "{e}");
    names_file(&e, &p);
}

#[test]
fn a_mapped_volume_is_not_held_to_the_memory_limit() {
    let t = TempDir::new("mapped-limit");
    let v = ball(DType::U16);
    let p = t.write("v.raw", &raw_bytes(&v, DType::U16));
    let small = ReadOptions {
        max_bytes: 1000,
        raw: Some(RawOptions::new(DIMS, DType::U16)),
        ..ReadOptions::default()
    };
    assert!(matches!(
        read_volume(&p, &small),
        Err(IoError::TooLarge { .. })
    ));
    let r = read_volume(
        &p,
        &ReadOptions {
            mmap: true,
            ..small
        },
    )
    .unwrap();
    assert!(is_mapped(&r));
    assert_eq!(values(&r.volume), values(&v));
}
