//! Integrators against analytic references on small scenes (two nested spheres
//! composited, a sphere's shadow on a floor, ambient occlusion between two planes), every
//! exact method giving the identical image for every integrator, and antialiasing as the
//! box-filtered larger image.

mod common;

use common::*;
use lipvol::integrator::{Light, Look, Occlusion, SurfaceStyle};
use lipvol::method::MethodOptions;
use lipvol::render::{self, Control, Frame};
use lipvol::{Camera, Method, Projection, Scene, Shading};

fn draw(scene: &Scene, m: Method, look: &Look, cam: &Camera, w: usize, h: usize) -> Frame {
    let isos: Vec<f64> = if look.surfaces.is_empty() {
        vec![0.0]
    } else {
        look.surfaces.iter().map(|s| s.iso).collect()
    };
    let p = scene
        .prepare_set(m, &isos, &MethodOptions::default())
        .unwrap();
    render::render_look(&p, cam, w, h, look, &Control::default()).unwrap()
}

/// The headlight colour of a surface facing the viewer at cosine `c` (the shading formula
/// written out, not the code's).
fn headlight(s: &Shading, base: [f64; 3], c: f64) -> [f64; 3] {
    std::array::from_fn(|k| {
        base[k] * (s.ambient + s.diffuse * c) + s.specular * c.powf(s.shininess)
    })
}

/// One opaque surface given its own colour is drawn in that colour, exactly as the plain
/// look draws a shading of that base colour (it was once drawn in the shading's base).
#[test]
fn one_opaque_surface_is_drawn_in_its_own_colour() {
    let (vol, _) = distance_sphere(33);
    let scene = Scene::new(vol).unwrap();
    let cam = Camera::orbit(
        scene.grid(),
        30.0,
        20.0,
        None,
        Projection::Perspective { fov_deg: 30.0 },
    )
    .unwrap();
    let red = [0.9, 0.1, 0.05];
    let styled = Look::styled(
        Shading::default(),
        &[(10.0, Some(red), 1.0)],
        Light::Headlight,
        false,
        None,
        1,
    );
    let plain_red = Look {
        surfaces: vec![SurfaceStyle {
            iso: 10.0,
            color: red,
            opacity: 1.0,
        }],
        ..Look::headlight(Shading {
            base: red,
            ..Shading::default()
        })
    };
    let default_base = Look::styled(
        Shading::default(),
        &[(10.0, None, 1.0)],
        Light::Headlight,
        false,
        None,
        1,
    );
    assert!(!styled.is_plain() && plain_red.is_plain() && default_base.is_plain());
    for m in [Method::Dda, Method::LipschitzPlus] {
        let got = draw(&scene, m, &styled, &cam, 48, 40);
        assert_eq!(
            got.rgba,
            draw(&scene, m, &plain_red, &cam, 48, 40).rgba,
            "{m:?}"
        );
        assert_ne!(
            got.rgba,
            draw(&scene, m, &default_base, &cam, 48, 40).rgba,
            "{m:?}"
        );
        assert!(got.depth.iter().any(|d| d.is_finite()));
    }
}

#[test]
fn nested_spheres_composite_front_to_back() {
    let (vol, c) = distance_sphere(41);
    let scene = Scene::new(vol).unwrap();
    let (r1, r2) = (8.0, 15.0);
    let (a1, a2) = (0.5, 0.3);
    let (col1, col2) = ([0.1, 0.3, 0.9], [0.9, 0.2, 0.1]);
    let shading = Shading {
        background: [20, 200, 40, 255],
        ..Shading::default()
    };
    let look = Look {
        surfaces: vec![
            SurfaceStyle {
                iso: r2,
                color: col2,
                opacity: a2,
            },
            SurfaceStyle {
                iso: r1,
                color: col1,
                opacity: a1,
            },
        ],
        ..Look::headlight(shading)
    };
    let eye_z = 60.0;
    let (w, h, view) = (9, 9, 6.0);
    let cam = ortho_down([c, c, eye_z], view);
    let bg = shading.background.map(|v| v as f64 / 255.0);
    for m in [Method::Dda, Method::LipschitzPlus] {
        let f = draw(&scene, m, &look, &cam, w, h);
        for py in 0..h {
            for px in 0..w {
                // The pixel's ray passes at distance b from the centre.
                let dx = ((px as f64 + 0.5) / w as f64 - 0.5) * view;
                let dy = ((py as f64 + 0.5) / h as f64 - 0.5) * view;
                let b = (dx * dx + dy * dy).sqrt();
                let cos = |r: f64| (1.0 - (b / r).powi(2)).sqrt();
                let (s2, s1) = (
                    headlight(&shading, col2, cos(r2)),
                    headlight(&shading, col1, cos(r1)),
                );
                // Outer front, inner front, inner back, outer back; then the background.
                let layers = [(a2, s2), (a1, s1), (a1, s1), (a2, s2)];
                let mut want = [0.0; 3];
                let mut t = 1.0;
                for (a, s) in layers {
                    for k in 0..3 {
                        want[k] += t * a * s[k];
                    }
                    t *= 1.0 - a;
                }
                for k in 0..3 {
                    want[k] += t * bg[k];
                }
                let i = py * w + px;
                let got = &f.rgba[4 * i..4 * i + 4];
                assert!(
                    close(got, want, 2.5),
                    "{m} pixel ({px},{py}): {got:?} vs {want:?}"
                );
                let depth = eye_z - (c + (r2 * r2 - b * b).sqrt());
                assert!(
                    (f.depth[i] as f64 - depth).abs() < 0.02,
                    "{m}: depth {} vs {depth}",
                    f.depth[i]
                );
            }
        }
    }
    // An opaque outer shell hides the inner one: the plain first-hit image.
    let opaque = Look {
        surfaces: vec![
            SurfaceStyle {
                iso: r2,
                color: shading.base,
                opacity: 1.0,
            },
            SurfaceStyle {
                iso: r1,
                color: col1,
                opacity: a1,
            },
        ],
        ..Look::headlight(shading)
    };
    let f = draw(&scene, Method::Dda, &opaque, &cam, w, h);
    let p = scene.prepare(Method::Dda, r2).unwrap();
    let plain = render::render(&p, &cam, w, h, &shading, &Control::default()).unwrap();
    assert_eq!(f.rgba, plain.rgba);
}

#[test]
fn sphere_casts_its_analytic_shadow_on_a_floor() {
    let n = 41;
    let c = 20.0;
    let (z0, s, r) = (8.0, [c, c, 19.0], 5.0);
    let vol = volume_f32([n; 3], [1.0; 3], |x, y, z| {
        let d = ((x - s[0]).powi(2) + (y - s[1]).powi(2) + (z - s[2]).powi(2)).sqrt();
        (r - d).max(z0 - z)
    });
    let scene = Scene::new(vol).unwrap();
    let shading = Shading::default();
    let l = {
        let v: [f64; 3] = [1.0, 0.0, 2.0];
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|x| x / n)
    };
    let look = Look {
        light: Light::Directional(l),
        shadows: true,
        ..Look::headlight(shading)
    };
    let (w, h, view) = (64, 64, 36.0);
    let eye_z = 45.0;
    let cam = ortho_down([c, c, eye_z], view);
    // The floor's colours (normal +z, viewer +z), written out.
    let half = {
        let v = [l[0], l[1], l[2] + 1.0];
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|x| x / n)
    };
    let lit: [f64; 3] = std::array::from_fn(|k| {
        shading.base[k] * (shading.ambient + shading.diffuse * l[2])
            + shading.specular * half[2].powf(shading.shininess)
    });
    let dark: [f64; 3] = std::array::from_fn(|k| shading.base[k] * shading.ambient);
    let mut counts = [0usize; 2];
    for m in Method::ALL.iter().copied().filter(|m| m.is_exact()) {
        let f = draw(&scene, m, &look, &cam, w, h);
        for py in 0..h {
            for px in 0..w {
                let i = py * w + px;
                let x = c + ((px as f64 + 0.5) / w as f64 - 0.5) * view;
                let y = c - ((py as f64 + 0.5) / h as f64 - 0.5) * view;
                let floor_t = eye_z - z0;
                if (f.depth[i] as f64 - floor_t).abs() > 1e-3 {
                    continue; // the sphere, or outside the volume
                }
                // Distance from the sphere's centre to the line towards the light.
                let q = [s[0] - x, s[1] - y, s[2] - z0];
                let along = q[0] * l[0] + q[1] * l[1] + q[2] * l[2];
                let d2 = q.iter().map(|v| v * v).sum::<f64>() - along * along;
                let d = d2.max(0.0).sqrt();
                let got = &f.rgba[4 * i..4 * i + 4];
                if d < r - 0.3 {
                    assert!(close(got, dark, 1.5), "{m} ({px},{py}) in shadow: {got:?}");
                    counts[0] += 1;
                } else if d > r + 0.3 {
                    assert!(
                        close(got, lit, 1.5),
                        "{m} ({px},{py}) lit: {got:?} vs {lit:?}"
                    );
                    counts[1] += 1;
                }
            }
        }
    }
    assert!(counts[0] > 7 * 100 && counts[1] > 7 * 1000, "{counts:?}");
}

/// Two planes `h` apart (`f = |z - z_mid|`, iso `h / 2`), seen from between them: with
/// occlusion radius `R > h` the unoccluded fraction of the floor is `h / R` (directions
/// uniform in cos theta); with `R < h` nothing occludes, so no ray reports its start.
#[test]
fn ambient_occlusion_between_two_planes_is_h_over_r() {
    let (nx, nz) = (61, 21);
    let (z0, gap) = (6.0, 6.0);
    let zm = z0 + gap / 2.0;
    let vol = volume_f32([nx, nx, nz], [1.0; 3], |_, _, z| (z - zm).abs());
    let scene = Scene::new(vol).unwrap();
    let shading = Shading::default();
    let c = 30.0;
    let cam = ortho_down([c, c, zm + 0.5], 4.0);
    for (radius, open) in [(12.0, gap / 12.0), (24.0, gap / 24.0), (5.0, 1.0)] {
        let look = Look {
            surfaces: vec![SurfaceStyle {
                iso: gap / 2.0,
                color: shading.base,
                opacity: 1.0,
            }],
            occlusion: Some(Occlusion { rays: 256, radius }),
            ..Look::headlight(shading)
        };
        let want: [f64; 3] = std::array::from_fn(|k| {
            open * shading.base[k] * (shading.ambient + shading.diffuse) + shading.specular
        });
        for m in [Method::Dda, Method::LipschitzPlus, Method::Distance] {
            let p = scene
                .prepare_set(m, &[gap / 2.0], &MethodOptions::default())
                .unwrap();
            let f = render::render_look(&p, &cam, 8, 8, &look, &Control::default()).unwrap();
            for i in 0..64 {
                let got = &f.rgba[4 * i..4 * i + 4];
                assert!((f.depth[i] as f64 - 0.5 - gap / 2.0).abs() < 1e-9);
                assert!(close(got, want, 2.0), "{m} R {radius}: {got:?} vs {want:?}");
            }
        }
    }
}

#[test]
fn every_exact_method_draws_the_same_image_with_every_integrator() {
    let mut rng = Rng(77);
    let (a, b) = (rng.range(0.3, 0.6), rng.range(0.3, 0.6));
    let vol = volume_f32([22, 19, 17], [1.0, 1.2, 0.9], move |x, y, z| {
        (a * x).sin() * (b * y).cos() + (0.4 * z).sin()
    });
    let scene = Scene::new(vol).unwrap();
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
    let looks = [
        Look::headlight(shading),
        Look {
            surfaces: two.clone(),
            ..Look::headlight(shading)
        },
        Look {
            light: Light::Point([hi[0] + 5.0, lo[1] - 3.0, hi[2] + 8.0]),
            shadows: true,
            ..Look::headlight(shading)
        },
        Look {
            surfaces: two.clone(),
            light: Light::Directional([0.3, -0.5, 1.0]),
            shadows: true,
            ..Look::headlight(shading)
        },
        Look {
            occlusion: Some(Occlusion {
                rays: 6,
                radius: 4.0,
            }),
            ..Look::headlight(shading)
        },
        Look {
            spp: 2,
            surfaces: two,
            ..Look::headlight(shading)
        },
    ];
    for (k, look) in looks.iter().enumerate() {
        let want = draw(&scene, Method::Dda, look, &cam, 40, 32);
        let hits = want.depth.iter().filter(|d| d.is_finite()).count();
        assert!(hits > 300, "look {k}: only {hits} pixels hit");
        for m in Method::ALL.iter().copied().filter(|m| m.is_exact()) {
            let got = draw(&scene, m, look, &cam, 40, 32);
            assert!(got.rgba == want.rgba, "look {k}: {m} differs from dda");
            assert!(
                got.depth == want.depth,
                "look {k}: {m} depth differs from dda"
            );
        }
    }
    // What needs the crossings query is refused for the sampling methods, before drawing.
    let p = scene.prepare(Method::March, 0.6).unwrap();
    let e = render::render_look(&p, &cam, 8, 8, &looks[2], &Control::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("need an exact method"), "{e}");
}

#[test]
fn k_by_k_samples_are_the_box_filtered_larger_image() {
    let (vol, c) = distance_sphere(25);
    let scene = Scene::new(vol).unwrap();
    let p = scene.prepare(Method::LipschitzPlus, 9.0).unwrap();
    let cam = Camera::look_at(
        [c + 30.0, c - 20.0, c + 25.0],
        [c; 3],
        [0.0, 0.0, 1.0],
        Projection::Perspective { fov_deg: 30.0 },
    )
    .unwrap();
    let shading = Shading::default();
    let (w, h) = (30, 20);
    let k = 3;
    let look = Look {
        spp: k as u32,
        ..Look::headlight(shading)
    };
    let aa = render::render_look(&p, &cam, w, h, &look, &Control::default()).unwrap();
    let big = render::render(&p, &cam, k * w, k * h, &shading, &Control::default()).unwrap();
    let mut partial = 0;
    for y in 0..h {
        for x in 0..w {
            for ch in 0..4 {
                let mut sum = 0.0;
                for j in 0..k {
                    for i in 0..k {
                        sum += big.rgba[4 * ((k * y + j) * k * w + k * x + i) + ch] as f64;
                    }
                }
                let want = sum / (k * k) as f64;
                let got = aa.rgba[4 * (y * w + x) + ch] as f64;
                assert!(
                    (got - want).abs() <= 1.0,
                    "({x},{y}) channel {ch}: {got} vs {want}"
                );
                if ch == 0 && want.fract() != 0.0 {
                    partial += 1;
                }
            }
        }
    }
    assert!(partial > 20, "only {partial} edge pixels");
    // One sample per pixel is the plain image.
    let one = render::render_look(
        &p,
        &cam,
        w,
        h,
        &Look::headlight(shading),
        &Control::default(),
    )
    .unwrap();
    let plain = render::render(&p, &cam, w, h, &shading, &Control::default()).unwrap();
    assert_eq!(one.rgba, plain.rgba);
}
