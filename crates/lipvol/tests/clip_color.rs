//! Clip planes, caps and colour by a field against analytic references: a sphere cut by a
//! plane (hit depths of the front, the back through the cut, the cap's depth and disk
//! radius), a clipped-away sphere casting no shadow, a floor coloured by a second volume
//! and by value; and every exact method drawing the identical image with clips, caps and
//! colours under every integrator.

mod common;

use std::sync::Arc;

use common::*;
use lipvol::clip::Clip;
use lipvol::colormap::Colormap;
use lipvol::integrator::{Caps, Light, Look, Occlusion, Solid, SurfaceStyle};
use lipvol::method::MethodOptions;
use lipvol::render::{self, Control, Frame};
use lipvol::surface_color::{ColorSource, SurfaceColor};
use lipvol::{Camera, Method, Projection, Scene, Shading};

fn draw(
    scene: &Scene,
    m: Method,
    isos: &[f64],
    look: &Look,
    cam: &Camera,
    w: usize,
    h: usize,
) -> Frame {
    let p = scene
        .prepare_set(m, isos, &MethodOptions::default())
        .unwrap();
    render::render_look(&p, cam, w, h, look, &Control::default()).unwrap()
}

/// The headlight colour of a surface facing the viewer head-on (the formula written out).
fn facing(s: &Shading, base: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|k| base[k] * (s.ambient + s.diffuse) + s.specular)
}

/// Seen from above along -z, the plane `z <= c + 9` cuts the sphere's top: where the plane
/// point is outside the sphere (`rho^2 + 16 > R^2`) the ray hits the front at
/// `z = c + sqrt(R^2 - rho^2)`; inside, it enters the solid through the cut and, without
/// caps, meets the back at `z = c - sqrt(R^2 - rho^2)`; with caps it stops on the plane,
/// `t = eye_z - (c + 9)`, inside the disk of radius `sqrt(R^2 - 81)`.
#[test]
fn sphere_cut_by_a_plane_has_analytic_depths_and_cap() {
    let n = 41;
    let (vol, c) = distance_sphere(n);
    let scene = Scene::new(vol).unwrap();
    let (r, cut, eye_z, view) = (13.0, 9.0, 45.0, 30.0);
    let mut clip = Clip::none();
    clip.add_plane([0.0, 0.0, 2.0], 2.0 * (c + cut)).unwrap();
    let shading = Shading::default();
    let plain = Look {
        clip: clip.clone(),
        ..Look::headlight(shading)
    };
    let capped = Look {
        caps: Some(Caps {
            solid: Solid::Below,
            map: Colormap::Viridis,
            range: (0.0, 20.0),
        }),
        ..plain.clone()
    };
    let (w, h) = (60, 60);
    let cam = ortho_down([c, c, eye_z], view);
    let disk = (r * r - cut * cut).sqrt();
    let mut counted = [0usize; 4];
    for m in Method::ALL.iter().copied().filter(|m| m.is_exact()) {
        let open = draw(&scene, m, &[r], &plain, &cam, w, h);
        let cap = draw(&scene, m, &[r], &capped, &cam, w, h);
        for py in 0..h {
            for px in 0..w {
                let i = py * w + px;
                let x = c + ((px as f64 + 0.5) / w as f64 - 0.5) * view;
                let y = c - ((py as f64 + 0.5) / h as f64 - 0.5) * view;
                let rho = ((x - c).powi(2) + (y - c).powi(2)).sqrt();
                // Trilinear reconstruction of |x - c| is within a few hundredths of a
                // cell of the sphere away from grazing rays; skip the rim and the cut's edge.
                if (rho - r).abs() < 1.0 || (rho - disk).abs() < 0.6 {
                    continue;
                }
                let (d_open, d_cap) = (open.depth[i] as f64, cap.depth[i] as f64);
                if rho > r {
                    assert!(
                        d_open.is_infinite() && d_cap.is_infinite(),
                        "{m} ({px},{py})"
                    );
                    continue;
                }
                let half = (r * r - rho * rho).sqrt();
                if rho > disk {
                    let want = eye_z - (c + half);
                    assert!(
                        (d_open - want).abs() < 0.1,
                        "{m} ({px},{py}) front {d_open} vs {want}"
                    );
                    assert_eq!(d_open, d_cap, "{m} ({px},{py}): no cap outside the disk");
                    counted[0] += 1;
                } else {
                    let back = eye_z - (c - half);
                    assert!(
                        (d_open - back).abs() < 0.1,
                        "{m} ({px},{py}) back {d_open} vs {back}"
                    );
                    assert_eq!(
                        cap.depth[i],
                        (eye_z - (c + cut)) as f32,
                        "{m} ({px},{py}) cap depth"
                    );
                    // The cap: the field's value at the plane point through the map, facing
                    // the viewer (normal +z).
                    let value = (rho * rho + cut * cut).sqrt();
                    let want = facing(&shading, Colormap::Viridis.of(value, (0.0, 20.0)));
                    let got = &cap.rgba[4 * i..4 * i + 4];
                    assert!(
                        close(got, want, 2.0),
                        "{m} ({px},{py}) cap {got:?} vs {want:?}"
                    );
                    counted[1] += 1;
                }
            }
        }
        counted[2] += 1;
    }
    assert!(counted[0] > 7 * 300 && counted[1] > 7 * 600, "{counted:?}");
}

/// The shadow scene of `tests/integrators.rs` with the sphere clipped away: the floor is
/// lit everywhere, exactly as a floor alone under the same clip.
#[test]
fn a_clipped_away_sphere_casts_no_shadow() {
    let n = 41;
    let c = 20.0;
    let (z0, s, r) = (8.0, [c, c, 19.0], 5.0);
    let with_sphere = volume_f32([n; 3], [1.0; 3], |x, y, z| {
        let d = ((x - s[0]).powi(2) + (y - s[1]).powi(2) + (z - s[2]).powi(2)).sqrt();
        (r - d).max(z0 - z)
    });
    let floor = volume_f32([n; 3], [1.0; 3], |_, _, z| z0 - z);
    let mut clip = Clip::none();
    clip.add_plane([0.0, 0.0, 1.0], 12.0).unwrap();
    let shading = Shading::default();
    let lit = Look {
        light: Light::Directional([1.0, 0.0, 2.0]),
        shadows: true,
        occlusion: Some(Occlusion {
            rays: 8,
            radius: 10.0,
        }),
        ..Look::headlight(shading)
    };
    let clipped = Look {
        clip,
        ..lit.clone()
    };
    let cam = ortho_down([c, c, 45.0], 36.0);
    let (a, b) = (Scene::new(with_sphere).unwrap(), Scene::new(floor).unwrap());
    for m in [Method::Dda, Method::LipschitzPlus, Method::Distance] {
        let got = draw(&a, m, &[0.0], &clipped, &cam, 48, 48);
        let want = draw(&b, m, &[0.0], &clipped, &cam, 48, 48);
        assert!(got.rgba == want.rgba && got.depth == want.depth, "{m}");
        // Unclipped, the sphere is drawn and shades the floor.
        let full = draw(&a, m, &[0.0], &lit, &cam, 48, 48);
        assert!(full.rgba != got.rgba, "{m}: the clip changed nothing");
    }
}

/// A floor `f = z0 - z` seen from above, coloured by a second volume `g = x` on the same
/// grid: each pixel is the map at its `x`, lit head-on. By value, every surface of a
/// composite takes its own iso-value's colour.
#[test]
fn floor_coloured_by_a_second_volume_and_by_value() {
    let (nx, nz) = (33, 12);
    let z0 = 5.0;
    let floor = volume_f32([nx, nx, nz], [1.0; 3], |_, _, z| z0 - z);
    let ramp = Arc::new(volume_f32([nx, nx, nz], [1.0; 3], |x, _, _| x));
    let scene = Scene::new(floor.clone()).unwrap();
    let shading = Shading::default();
    let c = 16.0;
    let cam = ortho_down([c, c, 20.0], 30.0);
    let color =
        SurfaceColor::new(ColorSource::Volume(ramp), Colormap::Magma, &floor, None).unwrap();
    assert_eq!(color.range, (0.0, 32.0));
    let look = Look {
        color: Some(color),
        ..Look::headlight(shading)
    };
    let (w, h) = (30, 30);
    for m in [Method::Dda, Method::Lipschitz, Method::March] {
        let f = draw(&scene, m, &[0.0], &look, &cam, w, h);
        for py in 0..h {
            for px in 0..w {
                let i = py * w + px;
                let x = c + ((px as f64 + 0.5) / w as f64 - 0.5) * 30.0;
                let want = facing(&shading, Colormap::Magma.of(x, (0.0, 32.0)));
                let got = &f.rgba[4 * i..4 * i + 4];
                assert!(close(got, want, 1.0), "{m} ({px},{py}) {got:?} vs {want:?}");
            }
        }
    }
    // By value: two floors (iso 0 at z = 5, iso -3 at z = 8), the upper one half opaque.
    let by_value = Look {
        surfaces: vec![
            SurfaceStyle {
                iso: -3.0,
                color: [1.0, 0.0, 0.0],
                opacity: 0.5,
            },
            SurfaceStyle {
                iso: 0.0,
                color: [0.0, 1.0, 0.0],
                opacity: 1.0,
            },
        ],
        color: Some(
            SurfaceColor::new(
                ColorSource::Value,
                Colormap::Grey,
                &floor,
                Some((-4.0, 1.0)),
            )
            .unwrap(),
        ),
        ..Look::headlight(shading)
    };
    let f = draw(&scene, Method::Dda, &[-3.0, 0.0], &by_value, &cam, 4, 4);
    let upper = facing(&shading, Colormap::Grey.of(-3.0, (-4.0, 1.0)));
    let lower = facing(&shading, Colormap::Grey.of(0.0, (-4.0, 1.0)));
    // Composited before rounding (and clamping), as `integrator.rs` states.
    let want: [f64; 3] = std::array::from_fn(|k| 0.5 * upper[k] + 0.5 * lower[k]);
    for i in 0..16 {
        assert!(
            close(&f.rgba[4 * i..4 * i + 4], want, 1.0),
            "{:?} vs {want:?} ({upper:?} over {lower:?})",
            &f.rgba[4 * i..4 * i + 4]
        );
    }
    // A colour volume on another lattice is refused, naming both sizes.
    let other = volume_f32([nx, nx, nz + 1], [1.0; 3], |x, _, _| x);
    let e = SurfaceColor::new(
        ColorSource::Volume(Arc::new(other)),
        Colormap::Magma,
        &floor,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("33 x 33 x 13") && e.contains("33 x 33 x 12"),
        "{e}"
    );
}

#[test]
fn every_exact_method_draws_the_same_clipped_coloured_image() {
    let mut rng = Rng(91);
    let (a, b) = (rng.range(0.3, 0.6), rng.range(0.3, 0.6));
    let vol = volume_f32([22, 19, 17], [1.0, 1.2, 0.9], move |x, y, z| {
        (a * x).sin() * (b * y).cos() + (0.4 * z).sin()
    });
    let second = Arc::new(volume_f32([22, 19, 17], [1.0, 1.2, 0.9], |x, y, z| {
        x * y - z
    }));
    let scene = Scene::new(vol.clone()).unwrap();
    let g = *scene.grid();
    let (lo, hi) = g.world_bounds();
    let cam = Camera::orbit(
        &g,
        -60.0,
        40.0,
        None,
        Projection::Perspective { fov_deg: 35.0 },
    )
    .unwrap();
    let shading = Shading::default();
    let mut clip = Clip::none();
    clip.add_plane([1.0, 0.4, -0.3], 14.0).unwrap();
    clip.add_box(
        [lo[0] + 2.0, lo[1] + 1.0, lo[2] - 1.0],
        [hi[0] - 1.5, hi[1] - 2.0, hi[2] - 3.0],
    )
    .unwrap();
    let caps = Some(Caps {
        solid: Solid::Above,
        map: Colormap::Turbo,
        range: vol.value_range(),
    });
    let two = vec![
        SurfaceStyle {
            iso: -0.2,
            color: [0.9, 0.4, 0.2],
            opacity: 0.45,
        },
        SurfaceStyle {
            iso: 0.6,
            color: [0.2, 0.5, 0.9],
            opacity: 1.0,
        },
    ];
    let by = |s: ColorSource| Some(SurfaceColor::new(s, Colormap::Cividis, &vol, None).unwrap());
    let base = Look {
        clip,
        caps,
        ..Look::headlight(shading)
    };
    let looks = [
        base.clone(),
        Look {
            surfaces: two.clone(),
            color: by(ColorSource::Value),
            ..base.clone()
        },
        Look {
            light: Light::Point([hi[0] + 5.0, lo[1] - 3.0, hi[2] + 8.0]),
            shadows: true,
            color: by(ColorSource::Gradient),
            ..base.clone()
        },
        Look {
            surfaces: two,
            light: Light::Directional([0.3, -0.5, 1.0]),
            shadows: true,
            occlusion: Some(Occlusion {
                rays: 5,
                radius: 4.0,
            }),
            color: by(ColorSource::Volume(second)),
            spp: 2,
            ..base.clone()
        },
    ];
    for (k, look) in looks.iter().enumerate() {
        let isos: Vec<f64> = if look.surfaces.is_empty() {
            vec![0.0]
        } else {
            look.surfaces.iter().map(|s| s.iso).collect()
        };
        let want = draw(&scene, Method::Dda, &isos, look, &cam, 40, 32);
        let hits = want.depth.iter().filter(|d| d.is_finite()).count();
        assert!(hits > 120, "look {k}: only {hits} pixels hit");
        for m in Method::ALL.iter().copied().filter(|m| m.is_exact()) {
            let got = draw(&scene, m, &isos, look, &cam, 40, 32);
            assert!(got.rgba == want.rgba, "look {k}: {m} differs from dda");
            assert!(
                got.depth == want.depth,
                "look {k}: {m} depth differs from dda"
            );
        }
    }
    // The caps are drawn: without them the image differs.
    let uncapped = Look {
        caps: None,
        ..base.clone()
    };
    let with = draw(&scene, Method::Dda, &[0.0], &base, &cam, 40, 32);
    let without = draw(&scene, Method::Dda, &[0.0], &uncapped, &cam, 40, 32);
    let differ = (0..40 * 32)
        .filter(|&i| with.depth[i] != without.depth[i])
        .count();
    assert!(differ > 30, "only {differ} cap pixels");
    // Caps without a clip are refused before a pixel is drawn.
    let p = scene.prepare(Method::Dda, 0.0).unwrap();
    let bad = Look {
        clip: Clip::none(),
        ..base
    };
    let e = render::render_look(&p, &cam, 4, 4, &bad, &Control::default()).unwrap_err();
    assert!(e.to_string().contains("clip plane"), "{e}");
}
