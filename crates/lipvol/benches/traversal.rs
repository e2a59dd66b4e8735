//! Criterion benches: every method on the same rays, so that ratios between methods can be
//! read from one run (`cargo bench -p lipvol --bench traversal`; add `-- --quick` for a
//! short run). Two scenes: the paper's 64^3 sphere and a 96^3 smooth random u8 field, each
//! 128 x 128 pixels from the default orbit. `lipvol bench` is the larger harness (real
//! volumes, JSON records, pixel checks against `dda`).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use lipvol::camera::{DEFAULT_AZIMUTH, DEFAULT_ELEVATION, DEFAULT_FOV};
use lipvol::render::{self, Control};
use lipvol::{AnyVolume, Camera, Method, Projection, Scene, Shading, generate};

fn scenes() -> Vec<(&'static str, AnyVolume, f64)> {
    vec![
        ("sphere64", generate::sphere(64).expect("valid size"), 655.0),
        (
            "blobs96",
            generate::blobs_u8([96; 3], 3).expect("valid size"),
            160.0,
        ),
    ]
}

fn traversal(c: &mut Criterion) {
    for (name, volume, iso) in scenes() {
        let scene = Scene::new(volume).expect("finite samples");
        let camera = Camera::orbit(
            scene.grid(),
            DEFAULT_AZIMUTH,
            DEFAULT_ELEVATION,
            None,
            Projection::Perspective {
                fov_deg: DEFAULT_FOV,
            },
        )
        .expect("valid camera");
        let shading = Shading::default();
        let mut group = c.benchmark_group(format!("render_128/{name}"));
        group.sample_size(10);
        for &method in Method::ALL {
            let prepared = scene.prepare(method, iso).expect("finite iso");
            group.bench_function(BenchmarkId::from_parameter(method.name()), |b| {
                b.iter(|| {
                    render::render(&prepared, &camera, 128, 128, &shading, &Control::default())
                        .expect("valid size")
                })
            });
        }
        group.finish();
    }
}

fn preprocessing(c: &mut Criterion) {
    let volume = generate::blobs_u8([128; 3], 5).expect("valid size");
    let mut group = c.benchmark_group("build");
    group.sample_size(10);
    group.bench_function("hierarchy_blobs128", |b| {
        b.iter(|| Scene::new(volume.clone()).expect("finite samples"))
    });
    let scene = Scene::new(volume.clone()).expect("finite samples");
    for method in [Method::Levoy, Method::Distance] {
        group.bench_function(format!("per_iso_{}_blobs128", method.name()), |b| {
            b.iter(|| scene.prepare(method, 160.0).expect("finite iso"))
        });
    }
    group.finish();
}

criterion_group!(benches, traversal, preprocessing);
criterion_main!(benches);
