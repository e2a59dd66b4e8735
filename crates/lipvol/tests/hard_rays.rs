//! Every exact method (the default first) against the independent oracle of
//! `common/oracle.rs` — not against `dda`, with which they share the walker and the cell
//! test — on the rays where a renderer breaks: along faces, edges and lattice lines,
//! through corners, starting inside, grazing a face, tangent to the surface; on 2x2x2
//! volumes, long empty runs, masks of several densities, constant volumes and thresholds
//! at and beyond the data range; for every sample type, so that the quantised 16-bit
//! bounds and the outward-rounded 32/64-bit bounds are all used by a traversal.
//!
//! Only the public API is used (`Scene`, `Prepared`, `render::trace`), so these tests hold
//! whatever the ray core looks like inside.

mod common;

use common::oracle;
use common::*;
use lipvol::ray::Ray;
use lipvol::render::{Control, trace};
use lipvol::{AnyVolume, DType, Grid, Method, Scene, Volume, Voxel};

/// Tolerance on hit parameters, in cells of index-space distance along the ray. The
/// oracle's bisection resolves a root to a few ulps; the methods' regula falsi to about
/// 1e-13 of the parameter, so this leaves room only for rounding.
const TOL_CELLS: f64 = 1e-9;

/// The methods that claim exactness, the default first.
fn exact_methods() -> Vec<Method> {
    let mut m = vec![Method::DEFAULT];
    m.extend(
        Method::ALL
            .iter()
            .copied()
            .filter(|m| m.is_exact() && *m != Method::DEFAULT),
    );
    assert!(m.len() >= 6, "expected the seven exact methods, got {m:?}");
    m
}

/// How many (ray, iso) pairs hit and missed in the oracle, and how many of the hits were
/// touches that the methods lost to rounding (see [`oracle::Rule::StrictFrom`]).
#[derive(Default, Debug, Clone, Copy)]
struct Counts {
    hits: usize,
    misses: usize,
    /// Touches reported at another point of the surface than the oracle's.
    touches_seen: usize,
    touches_lost: usize,
}

/// Compares every exact method with the oracle on every ray and threshold. A method must
/// give the oracle's first hit; where the oracle's hit is a touch that is not followed
/// at once by a strict crossing (the iso-value met exactly at one lattice point), it may
/// instead give the strict crossing (or none, if there is none): in exact arithmetic the
/// touch is a hit, but whether the rounded ray position meets the lattice point is
/// rounding's choice. Such cases are counted, and must stay rare.
fn compare(name: &str, volume: &AnyVolume, isos: &[f64], rays: &[Ray]) -> Counts {
    let scene = Scene::new(volume.clone()).unwrap();
    let g = *scene.grid();
    let mut counts = Counts::default();
    for &iso in isos {
        let expect: Vec<Option<f64>> = rays
            .iter()
            .map(|r| oracle::first_hit(volume, r, iso))
            .collect();
        let alternatives: Vec<Vec<Option<f64>>> = rays
            .iter()
            .map(|r| oracle::touch_alternatives(volume, r, iso))
            .collect();
        for e in &expect {
            match e {
                Some(_) => counts.hits += 1,
                None => counts.misses += 1,
            }
        }
        let mut wrong = Vec::new();
        for m in exact_methods() {
            let prepared = scene.prepare(m, iso).unwrap();
            let (got, _) = trace(&prepared, rays, &Control::default()).unwrap();
            for (i, (e, t)) in expect.iter().zip(&got).enumerate() {
                let t = t.is_finite().then_some(*t);
                let scale = oracle::clip(&g, &rays[i]).map_or(1.0, |c| c.cells_per_t);
                let same = |a: Option<f64>, b: Option<f64>| match (a, b) {
                    (None, None) => true,
                    (Some(a), Some(b)) => ((a - b) * scale).abs() <= TOL_CELLS,
                    _ => false,
                };
                if same(*e, t) {
                    continue;
                }
                // Where the first hit is a touch (no strict crossing there), rounding of the
                // ray's position decides whether it is seen: a method may report another
                // point of the surface, or the strict crossing, or none if there is none,
                // but never skip a strict crossing from the side it started on.
                // (A strict crossing may precede the reported point by up to the 1e-6
                // cells only inside a flat: where the field is within rounding of iso, a
                // root is ill-conditioned, e.g. on a ray grazing a face at 1e-9.)
                let not_before = |b: f64| {
                    alternatives[i].iter().any(|a| {
                        a.is_none_or(|a| {
                            let lag = (b - a) * scale;
                            lag <= TOL_CELLS
                                || (lag <= 1e-6 && oracle::on_surface(volume, &rays[i], a, iso))
                        })
                    })
                };
                match t {
                    Some(b) if oracle::on_surface(volume, &rays[i], b, iso) && not_before(b) => {
                        counts.touches_seen += 1;
                        continue;
                    }
                    None if alternatives[i].iter().any(|a| a.is_none()) => {
                        counts.touches_lost += 1;
                        continue;
                    }
                    _ => {}
                }
                if alternatives[i].iter().any(|a| same(*a, t)) {
                    counts.touches_lost += 1;
                    continue;
                }
                wrong.push(format!(
                    "{m} ray {i} {:?}: oracle {e:?} (strict {:?}), method {t:?}",
                    rays[i], alternatives[i]
                ));
            }
        }
        assert!(
            wrong.is_empty(),
            "{name} ({}, iso {iso}): {} disagreements with the oracle:\n{}",
            volume.dtype(),
            wrong.len(),
            wrong[..wrong.len().min(12)].join("\n")
        );
    }
    // Touches are lattice-aligned coincidences, not a way out of the test: at most 5% of
    // the hits, per method.
    let per_method = counts.touches_lost / exact_methods().len();
    assert!(
        per_method * 20 <= counts.hits.max(20),
        "{name} ({}): {per_method} touches lost per method of {} hits",
        volume.dtype(),
        counts.hits
    );
    if counts.touches_lost + counts.touches_seen > 0 {
        eprintln!(
            "{name} ({}): {counts:?} (touch counts summed over methods)",
            volume.dtype()
        );
    }
    counts
}

/// Rays that only touch or graze the box and its faces: lying in a face, tilted off a face
/// by a hair (inwards and outwards), through a single corner, and along lattice lines
/// through the interior samples.
fn grazing_rays(g: &Grid, rng: &mut Rng, n: usize) -> Vec<Ray> {
    let far: [f64; 3] = std::array::from_fn(|a| (g.dims[a] - 1) as f64);
    let world =
        |p: [f64; 3]| -> [f64; 3] { std::array::from_fn(|a| g.origin[a] + p[a] * g.spacing[a]) };
    let mut rays = Vec::new();
    for i in 0..n {
        let a = i % 3;
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        let mut p = [0.0; 3];
        p[a] = if rng.unit() < 0.5 { 0.0 } else { far[a] };
        p[b] = -1.5;
        p[c] = rng.range(0.0, far[c]);
        let mut d = [0.0; 3];
        d[b] = 1.0;
        d[c] = rng.range(-0.3, 0.3);
        // In the face, or tilted into / out of the box by 1e-9 per unit.
        d[a] = [0.0, 1e-9, -1e-9][i % 3];
        rays.push(Ray::new(world(p), d).unwrap());
    }
    // Through one corner of the box only (a zero-length segment), and along a box edge.
    rays.push(Ray::new(world([-1.0, -1.0, far[2] + 1.0]), [1.0, 1.0, -1.0]).unwrap());
    rays.push(Ray::new(world([-1.0, 0.0, 0.0]), [1.0, 0.0, 0.0]).unwrap());
    // Along interior lattice lines (through samples, cell edges and corners).
    for j in 0..g.dims[1].min(4) {
        for k in 0..g.dims[2].min(4) {
            rays.push(
                Ray::new(world([far[0] + 2.0, j as f64, k as f64]), [-1.0, 0.0, 0.0]).unwrap(),
            );
        }
    }
    rays
}

/// Every kind of hard ray, plus random ones.
fn hard_rays(g: &Grid, seed: u64, random: usize) -> Vec<Ray> {
    let mut rng = Rng(seed);
    let mut rays: Vec<Ray> = (0..random).map(|_| random_ray(g, &mut rng)).collect();
    rays.extend(inside_rays(g, &mut rng, random / 2));
    rays.extend(face_and_edge_rays(g));
    rays.extend(grazing_rays(g, &mut rng, 30));
    rays
}

/// A volume of type `dtype` with sample `(i, j, k)` = `value(i, j, k)` (rounded to the
/// type).
fn volume_of(dtype: DType, g: Grid, value: impl Fn(usize, usize, usize) -> f64) -> AnyVolume {
    fn build<T: Voxel>(g: Grid, value: &dyn Fn(usize, usize, usize) -> f64) -> Volume<T> {
        let mut data = Vec::with_capacity(g.sample_count());
        for k in 0..g.dims[2] {
            for j in 0..g.dims[1] {
                for i in 0..g.dims[0] {
                    data.push(T::from_f64(value(i, j, k)));
                }
            }
        }
        Volume::new(g, data).unwrap()
    }
    match dtype {
        DType::U8 => AnyVolume::U8(build(g, &value)),
        DType::I8 => AnyVolume::I8(build(g, &value)),
        DType::U16 => AnyVolume::U16(build(g, &value)),
        DType::I16 => AnyVolume::I16(build(g, &value)),
        DType::U32 => AnyVolume::U32(build(g, &value)),
        DType::I32 => AnyVolume::I32(build(g, &value)),
        DType::F32 => AnyVolume::F32(build(g, &value)),
        DType::F64 => AnyVolume::F64(build(g, &value)),
    }
}

/// The map from `phi` in `[-1, 1]` onto most of `dtype`'s range, so that quantised bounds
/// are exercised at full scale and float bounds at magnitudes where rounding to f32 is not
/// exact.
fn type_map(dtype: DType) -> fn(f64) -> f64 {
    match dtype {
        DType::U8 => |p| (p + 1.0) * 127.5,
        DType::I8 => |p| p * 127.0,
        DType::U16 => |p| (p + 1.0) * 32767.5,
        DType::I16 => |p| p * 32767.0,
        DType::U32 => |p| (p + 1.0) * 2.0e9,
        DType::I32 => |p| p * 2.0e9,
        DType::F32 => |p| p * 1234.567,
        DType::F64 => |p| p * 3.3e-3 + 0.1,
    }
}

/// [`volume_of`] with `phi` mapped by [`type_map`]; returns the map too.
fn typed_volume(
    dtype: DType,
    g: Grid,
    phi: impl Fn(usize, usize, usize) -> f64,
) -> (AnyVolume, fn(f64) -> f64) {
    let map = type_map(dtype);
    (volume_of(dtype, g, |i, j, k| map(phi(i, j, k))), map)
}

const ALL_TYPES: [DType; 8] = [
    DType::U8,
    DType::I8,
    DType::U16,
    DType::I16,
    DType::U32,
    DType::I32,
    DType::F32,
    DType::F64,
];

/// Thresholds for a volume: mid-range values, a sample value itself (a flat contact for
/// integer types), and the data's minimum and maximum.
fn thresholds(v: &AnyVolume, map: fn(f64) -> f64) -> Vec<f64> {
    let (lo, hi) = v.value_range();
    let sample = with_volume_first(v);
    vec![map(-0.3), map(0.05), map(0.45), sample, lo, hi]
}

fn with_volume_first(v: &AnyVolume) -> f64 {
    lipvol::with_volume!(v, vol => vol.samples()[vol.samples().len() / 3].to_f64())
}

#[test]
fn every_sample_type_on_hard_rays() {
    let shapes: [([usize; 3], [f64; 3]); 3] = [
        ([9, 8, 7], [1.0, 1.0, 1.0]),
        ([14, 11, 9], [0.7, 1.3, 2.1]),
        ([3, 2, 5], [1.0, 0.6, 1.9]),
    ];
    for (si, (dims, spacing)) in shapes.into_iter().enumerate() {
        let g = grid(dims, spacing);
        let rays = hard_rays(&g, 100 + si as u64, 150);
        for (ti, dtype) in ALL_TYPES.into_iter().enumerate() {
            // A smooth field on even types, noise on odd ones: both kinds on every shape.
            let seed = 7 + 13 * si as u64 + ti as u64;
            let (v, map) = if ti % 2 == 0 {
                typed_volume(dtype, g, |i, j, k| {
                    let (x, y, z) = (i as f64, j as f64, k as f64);
                    ((0.61 * x).sin() * (0.47 * y).cos() + 0.6 * (0.53 * z + 0.3 * x).sin()) / 1.6
                })
            } else {
                let mut rng = Rng(seed);
                let noise: Vec<f64> = (0..g.sample_count())
                    .map(|_| rng.range(-1.0, 1.0))
                    .collect();
                typed_volume(dtype, g, move |i, j, k| noise[g.index(i, j, k)])
            };
            let isos = thresholds(&v, map);
            let c = compare("hard rays", &v, &isos, &rays);
            assert!(
                c.hits > rays.len() / 2 && c.misses > rays.len() / 4,
                "{dtype} {dims:?}: {c:?} is not a test of both hits and misses"
            );
        }
    }
}

#[test]
fn two_by_two_by_two_volumes() {
    let g = grid([2, 2, 2], [1.0, 0.8, 1.3]);
    let mut rng = Rng(2222);
    let mut total = Counts::default();
    for (ti, dtype) in ALL_TYPES.into_iter().enumerate() {
        for trial in 0..4 {
            let corners: Vec<f64> = (0..8).map(|_| rng.range(-1.0, 1.0)).collect();
            let (v, map) = typed_volume(dtype, g, move |i, j, k| corners[i + 2 * j + 4 * k]);
            let rays = hard_rays(&g, 300 + 10 * ti as u64 + trial, 200);
            let c = compare("2x2x2", &v, &thresholds(&v, map), &rays);
            total.hits += c.hits;
            total.misses += c.misses;
        }
    }
    assert!(total.hits > 10_000 && total.misses > 5_000, "{total:?}");
}

/// The tangent rule, on fields where the touch is exact in floating point.
///
/// On a 2x2x2 cell with `f = A * u * v` (corners `V[1,1,c] = A`, others 0) and spacing
/// equal to the ray's direction component, the index-space ray `u = s, v = 1 - s` is exact,
/// and `f(s) = A s (1 - s)` peaks at `A / 4`, reached exactly at `s = 1/2`:
/// - an iso-value just above the peak is never reached: no hit (a graze is not a hit);
/// - just below, the first of the two crossings, `s = 1/2 - sqrt(1/4 - iso/A)`;
/// - exactly the peak: the ray reaches `f = iso` at one point, which counts as leaving
///   the start side (`f - iso == 0`), so it is a hit at `s = 1/2`.
///
/// The same with `f = A (1 - u v)` for a ray starting above the iso-value.
#[test]
fn tangent_touch_rule_is_exact() {
    let probe = Ray::new([0.0, 0.0, 0.0], [1.0, -1.0, 0.0]).unwrap();
    let s = probe.dir[0];
    let g = Grid::new([2, 2, 2], [s, s, 1.0], [0.0; 3]).unwrap();
    let ray = Ray::new([0.0, s, 0.5], [1.0, -1.0, 0.0]).unwrap();
    let c = oracle::clip(&g, &ray).unwrap();
    assert_eq!((c.d[0], c.d[1], c.t0, c.t1), (1.0, -1.0, 0.0, 1.0));
    for dtype in ALL_TYPES {
        // Values whose quarter-span sums are exact; the f64 pair is not representable in
        // f32 (outward-rounded bounds), the 16-bit pairs span most of the type (quantised).
        let (lo, hi): (f64, f64) = match dtype {
            DType::U8 => (0.0, 252.0),
            DType::I8 => (-64.0, 124.0),
            DType::U16 => (100.0, 65532.0),
            DType::I16 => (-32764.0, 32760.0),
            DType::U32 => (0.0, 4.0e9),
            DType::I32 => (-2.0e9, 2.0e9),
            DType::F32 => (-1234.5, 1000.25),
            DType::F64 => (1.0 + 2f64.powi(-40), 1.5 + 2f64.powi(-40)),
        };
        let span = hi - lo;
        for flipped in [false, true] {
            let v = volume_of(dtype, g, |i, j, _| {
                let uv = (i * j) as f64;
                if flipped {
                    hi - span * uv
                } else {
                    lo + span * uv
                }
            });
            // The extreme of f along the ray, reached at s = 1/2.
            let peak = if flipped {
                hi - span / 4.0
            } else {
                lo + span / 4.0
            };
            let eps = span * 2f64.powi(-30);
            let (beyond, short) = if flipped {
                (peak - eps, peak + eps)
            } else {
                (peak + eps, peak - eps)
            };
            let root = 0.5 - (eps / span).sqrt();
            let name = format!("{dtype} flipped={flipped}");
            let rays = [ray];
            for m in exact_methods() {
                let scene = Scene::new(v.clone()).unwrap();
                let hit = |iso: f64| {
                    let p = scene.prepare(m, iso).unwrap();
                    let t = trace(&p, &rays, &Control::default()).unwrap().0[0];
                    t.is_finite().then_some(t)
                };
                assert_eq!(
                    hit(beyond),
                    None,
                    "{name}: {m} hit a surface the ray only grazes"
                );
                let t = hit(short).unwrap_or_else(|| panic!("{name}: {m} missed a real crossing"));
                assert!(
                    (t - root).abs() < 1e-9,
                    "{name}: {m} hit {t}, closed form {root}"
                );
                assert_eq!(hit(peak), Some(0.5), "{name}: {m} on the exact touch");
            }
            assert_eq!(oracle::first_hit(&v, &ray, beyond), None, "{name}: oracle");
            // Near a double root f is flat to within an ulp over ~sqrt(ulp): the oracle's
            // bisection on the trilinear formula can only place the touch that well.
            let o = oracle::first_hit(&v, &ray, peak).expect("oracle misses the exact touch");
            assert!((o - 0.5).abs() < 1e-7, "{name}: oracle touch at {o}");
            let o = oracle::first_hit(&v, &ray, short).unwrap();
            assert!((o - root).abs() < 1e-9, "{name}: oracle {o} vs {root}");
        }
    }
}

#[test]
fn rays_starting_inside() {
    let mut rng = Rng(4040);
    let sphere = lipvol::generate::sphere(17).unwrap();
    let noise = {
        let g = grid([11, 9, 13], [1.0, 0.5, 1.5]);
        let values: Vec<f64> = (0..g.sample_count())
            .map(|_| rng.range(0.0, 65535.0))
            .collect();
        volume_of(DType::U16, g, |i, j, k| values[g.index(i, j, k)])
    };
    let mask = mask_u8([15, 12, 10], &mut rng, 0.05);
    for (name, v, isos) in [
        ("sphere", sphere, vec![9.0, 40.0, 64.0]),
        ("noise u16", noise, vec![1000.0, 32767.5, 60000.0]),
        ("mask", mask, vec![127.5, 1.0]),
    ] {
        let g = *v.grid();
        let mut rng = Rng(77);
        let rays = inside_rays(&g, &mut rng, 400);
        let c = compare(name, &v, &isos, &rays);
        assert!(c.hits > 300 && c.misses > 20, "{name}: {c:?}");
    }
}

#[test]
fn long_empty_runs() {
    // A blob at the far end of a 300-cell row: empty space far longer than any octree
    // node or the distance map's 255-cell cap.
    let g = grid([301, 9, 8], [1.0; 3]);
    for dtype in [DType::F32, DType::U8, DType::I16] {
        let v = volume_of(dtype, g, |x, y, z| {
            let (dx, dy, dz) = (x as f64 - 296.0, y as f64 - 4.0, z as f64 - 3.5);
            20.0 * (dx * dx + dy * dy + dz * dz).sqrt()
        });
        let mut rays = hard_rays(&g, 21, 100);
        let mut along = Vec::new();
        for y in [3.7, 4.0, 4.2] {
            for z in [3.0, 3.5, 4.1] {
                along.push(Ray::new([-5.0, y, z], [1.0, 0.0, 0.0]).unwrap());
                along.push(Ray::new([-5.0, y, z], [1.0, 0.001, -0.002]).unwrap());
                along.push(Ray::new([0.0, y, z], [1.0, 0.0, 0.0]).unwrap());
            }
        }
        rays.extend(along.iter().copied());
        compare("long", &v, &[40.0, 60.0], &rays);
        // Every ray along the row reaches the blob.
        let c = compare("long row", &v, &[40.0, 60.0], &along);
        assert_eq!((c.hits, c.misses), (2 * along.len(), 0), "{dtype}");
    }
}

#[test]
fn masks_of_several_densities() {
    let mut rng = Rng(5150);
    for (dims, density) in [
        ([40, 33, 29], 0.002),
        ([19, 21, 14], 0.02),
        ([13, 11, 12], 0.2),
        ([9, 10, 8], 0.7),
    ] {
        let g = grid(dims, [1.0, 1.1, 0.9]);
        for dtype in [DType::U8, DType::U16, DType::F64] {
            let hi = if dtype == DType::U16 { 65535.0 } else { 255.0 };
            let bits: Vec<bool> = (0..g.sample_count())
                .map(|_| rng.unit() < density)
                .collect();
            let v = volume_of(
                dtype,
                g,
                |i, j, k| if bits[g.index(i, j, k)] { hi } else { 0.0 },
            );
            let rays = hard_rays(&g, 600 + (density * 1000.0) as u64, 200);
            let c = compare("mask", &v, &[0.5 * hi, 1.0, hi, 0.0], &rays);
            assert!(
                c.hits > 100 && c.misses > 20,
                "{dims:?} {density} {dtype}: {c:?}"
            );
        }
    }
}

#[test]
fn constant_volumes() {
    let g = grid([6, 7, 8], [1.0, 0.7, 1.2]);
    let rays = hard_rays(&g, 5, 200);
    for dtype in ALL_TYPES {
        let v = volume_of(dtype, g, |_, _, _| 5.0);
        let scene = Scene::new(v.clone()).unwrap();
        for m in exact_methods() {
            let hits = |iso: f64| {
                let p = scene.prepare(m, iso).unwrap();
                trace(&p, &rays, &Control::default()).unwrap().0
            };
            // Equal to the constant: a hit where the ray enters the box, by this test's own
            // clipping (not lipvol's), on every ray that meets the box.
            let mut entering = 0;
            for (r, t) in rays.iter().zip(hits(5.0)) {
                match oracle::clip(&g, r) {
                    Some(c) => {
                        entering += 1;
                        assert!(
                            ((t - c.t0) * c.cells_per_t).abs() <= 1e-12,
                            "{dtype} {m}: hit {t}, entry {}",
                            c.t0
                        );
                    }
                    None => assert!(
                        t.is_infinite(),
                        "{dtype} {m}: hit {t} on a ray that misses the box"
                    ),
                }
            }
            assert!(
                entering > 200 && entering < rays.len(),
                "{entering} of {}",
                rays.len()
            );
            for iso in [4.0, 5.5, -1e9, 1e9] {
                assert!(
                    hits(iso).iter().all(|t| t.is_infinite()),
                    "{dtype} {m} iso {iso}"
                );
            }
        }
    }
}

#[test]
fn thresholds_at_and_beyond_the_data_range() {
    let g = grid([12, 11, 13], [1.0, 1.5, 0.8]);
    for dtype in [DType::F32, DType::U16, DType::I16, DType::F64] {
        let v = volume_of(dtype, g, |x, y, z| {
            let (x, y, z) = (x as f64, y as f64, z as f64);
            100.0 * ((x - 5.5).powi(2) + (y - 4.0).powi(2) + (z - 6.2).powi(2))
        });
        let (lo, hi) = v.value_range();
        let rays = hard_rays(&g, 23, 300);
        // The maximum is reached at one box corner only: the corner, face and edge rays
        // through it hit there, every other ray misses. The minimum is a sample near the
        // centre: only rays through it (lattice lines) hit.
        let at_hi = compare("max", &v, &[hi], &rays);
        assert!(
            at_hi.hits >= 3 && at_hi.misses > 300,
            "{dtype} max: {at_hi:?}"
        );
        let at_lo = compare("min", &v, &[lo], &rays);
        assert!(at_lo.misses > 300, "{dtype} min: {at_lo:?}");
        let mid = compare("mid", &v, &[0.5 * (lo + hi), lo + 0.01 * (hi - lo)], &rays);
        assert!(mid.hits > 300, "{dtype} mid: {mid:?}");
        let out = compare("outside", &v, &[lo - 1.0, hi + 1.0, -1e30, 1e30], &rays);
        assert_eq!(out.hits, 0, "{dtype}");
    }
}
