//! The viewer's server on port 0, driven as the page drives it: HTTP endpoints, WebSocket
//! frames compared with direct renders of the same parameters, refusals, malformed input.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::Arc;
use std::time::Duration;

use lipvol::camera::{DEFAULT_AZIMUTH, DEFAULT_ELEVATION, DEFAULT_FOV};
use lipvol::render::{self, Control};
use lipvol::{Camera, Method, Projection, Scene, Shading};
use lipvol_view::request::default_distance;
use lipvol_view::{Viewer, ViewerConfig};
use serde_json::{Value, json};
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

type Socket = WebSocket<MaybeTlsStream<TcpStream>>;

fn scene() -> Arc<Scene> {
    Arc::new(Scene::new(lipvol::generate::blobs_u8([40, 36, 32], 7).unwrap()).unwrap())
}

fn start(scene: Arc<Scene>) -> Viewer {
    Viewer::start(
        scene,
        &ViewerConfig {
            name: "blobs.nrrd".into(),
            ..ViewerConfig::default()
        },
    )
    .unwrap()
}

fn get(url: &str) -> Vec<u8> {
    ureq::get(url)
        .call()
        .unwrap_or_else(|e| panic!("{url}: {e}"))
        .body_mut()
        .with_config()
        .limit(256 << 20)
        .read_to_vec()
        .unwrap()
}

fn get_json(url: &str) -> Value {
    serde_json::from_slice(&get(url)).unwrap()
}

/// A raw HTTP/1.1 GET with chosen headers; the status code.
fn status(viewer: &Viewer, path: &str, headers: &[(&str, &str)]) -> u16 {
    let out = raw_get(viewer, path, headers);
    out.split_whitespace().nth(1).unwrap().parse().unwrap()
}

/// A raw HTTP/1.1 GET with chosen headers; the whole response as text.
fn raw_get(viewer: &Viewer, path: &str, headers: &[(&str, &str)]) -> String {
    let mut s = TcpStream::connect(viewer.addr()).unwrap();
    let mut req = format!("GET {path} HTTP/1.1\r\nConnection: close\r\n");
    let has_host = headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host"));
    if !has_host {
        req += &format!("Host: {}\r\n", viewer.addr());
    }
    for (k, v) in headers {
        req += &format!("{k}: {v}\r\n");
    }
    req += "\r\n";
    s.write_all(req.as_bytes()).unwrap();
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    String::from_utf8_lossy(&out).into_owned()
}

fn token_path(viewer: &Viewer) -> String {
    viewer
        .url()
        .splitn(4, '/')
        .nth(3)
        .map(|p| format!("/{p}"))
        .unwrap()
}

fn ws_url(viewer: &Viewer) -> String {
    format!("{}ws", viewer.url().replacen("http://", "ws://", 1))
}

fn connect(viewer: &Viewer, origin: Option<&str>) -> Result<Socket, tungstenite::Error> {
    let mut req = ws_url(viewer).into_client_request().unwrap();
    if let Some(o) = origin {
        req.headers_mut().insert("Origin", o.parse().unwrap());
    }
    let (mut ws, _) = tungstenite::connect(req)?;
    if let MaybeTlsStream::Plain(s) = ws.get_mut() {
        s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    }
    Ok(ws)
}

/// A frame reply: its header and the decoded RGB pixels.
struct Reply {
    header: Value,
    rgb: Vec<u8>,
}

enum Answer {
    Frame(Reply),
    Error(Value),
}

fn receive(ws: &mut Socket) -> Answer {
    loop {
        match ws.read().unwrap() {
            Message::Binary(b) => {
                let n = u32::from_le_bytes(b[..4].try_into().unwrap()) as usize;
                let header: Value = serde_json::from_slice(&b[4..4 + n]).unwrap();
                let mut d = jpeg_decoder::Decoder::new(&b[4 + n..]);
                let rgb = d.decode().unwrap();
                let info = d.info().unwrap();
                assert_eq!(
                    (info.width as u64, info.height as u64),
                    (
                        header["width"].as_u64().unwrap(),
                        header["height"].as_u64().unwrap()
                    )
                );
                return Answer::Frame(Reply { header, rgb });
            }
            Message::Text(t) => return Answer::Error(serde_json::from_str(t.as_str()).unwrap()),
            _ => continue,
        }
    }
}

fn frame(ws: &mut Socket) -> Reply {
    match receive(ws) {
        Answer::Frame(f) => f,
        Answer::Error(e) => panic!("expected a frame, got {e}"),
    }
}

fn error(ws: &mut Socket) -> Value {
    match receive(ws) {
        Answer::Error(e) => e,
        Answer::Frame(f) => panic!("expected an error, got frame {}", f.header),
    }
}

fn send(ws: &mut Socket, v: &Value) {
    ws.send(Message::Text(v.to_string().into())).unwrap();
}

/// The direct render of the CLI's default orbit, RGB.
fn reference(
    scene: &Scene,
    iso: f64,
    method: Method,
    w: usize,
    h: usize,
    shading: &Shading,
) -> Vec<u8> {
    let prepared = scene.prepare(method, iso).unwrap();
    let camera = Camera::orbit(
        scene.grid(),
        DEFAULT_AZIMUTH,
        DEFAULT_ELEVATION,
        Some(default_distance(scene.grid()).unwrap()),
        Projection::Perspective {
            fov_deg: DEFAULT_FOV,
        },
    )
    .unwrap();
    let f = render::render(&prepared, &camera, w, h, shading, &Control::default()).unwrap();
    f.rgba.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

fn mean_abs_diff(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(&x, &y)| (x as f64 - y as f64).abs())
        .sum::<f64>()
        / a.len() as f64
}

const COLOR: [u8; 3] = [200, 120, 60];
const BACKGROUND: [u8; 3] = [20, 30, 40];

fn shading() -> Shading {
    Shading {
        base: COLOR.map(|c| c as f64 / 255.0),
        background: [BACKGROUND[0], BACKGROUND[1], BACKGROUND[2], 255],
        ..Shading::default()
    }
}

fn request(seq: u64, iso: f64, w: usize, h: usize, method: &str) -> Value {
    json!({
        "seq": seq, "iso": iso, "size": [w, h], "quality": 95,
        "options": { "method": method, "color": COLOR, "background": BACKGROUND },
    })
}

#[test]
fn page_and_json_endpoints() {
    let sc = scene();
    let v = start(sc.clone());
    assert!(v.url().starts_with("http://127.0.0.1:"));
    let page = String::from_utf8(get(v.url())).unwrap();
    assert!(page.contains("app.js") && page.contains("iso-slider"));
    let js = String::from_utf8(get(&format!("{}app.js", v.url()))).unwrap();
    assert!(js.contains("WebSocket"));
    assert!(!get(&format!("{}style.css", v.url())).is_empty());

    let info = get_json(&format!("{}api/info", v.url()));
    assert_eq!(info["dims"], json!([40, 36, 32]));
    assert_eq!(info["dtype"], "uint8");
    assert_eq!(info["name"], "blobs.nrrd");
    let (lo, hi) = sc.volume().value_range();
    assert_eq!(info["value_range"], json!([lo, hi]));
    let iso = info["defaults"]["iso"].as_f64().unwrap();
    assert!(iso > lo && iso < hi, "{iso}");
    let names: Vec<&str> = info["methods"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"dda") && names.contains(&"lipschitz"));

    let hist = get_json(&format!("{}api/histogram", v.url()));
    let counts: Vec<u64> = serde_json::from_value(hist["counts"].clone()).unwrap();
    assert_eq!(counts.iter().sum::<u64>(), 40 * 36 * 32);
    // Samples below the default iso, counted directly.
    let samples = match sc.volume() {
        lipvol::AnyVolume::U8(v) => v.samples().to_vec(),
        _ => unreachable!(),
    };
    let (lo_h, hi_h) = (hist["lo"].as_f64().unwrap(), hist["hi"].as_f64().unwrap());
    let first_bin = samples
        .iter()
        .filter(|&&s| (s as f64) < lo_h + (hi_h - lo_h) / 256.0)
        .count() as u64;
    assert_eq!(counts[0], first_bin);
}

#[test]
fn refuses_without_token_or_with_foreign_headers() {
    let v = start(scene());
    let tp = token_path(&v);
    assert_eq!(status(&v, &tp, &[]), 200);
    assert_eq!(status(&v, "/", &[]), 403);
    assert_eq!(status(&v, "/api/info", &[]), 403);
    let wrong = format!("/{}/api/info", "0".repeat(32));
    assert_eq!(status(&v, &wrong, &[]), 403);
    // DNS rebinding: the right token under a foreign host name.
    assert_eq!(status(&v, &tp, &[("Host", "attacker.example")]), 403);
    let foreign = [("Origin", "http://attacker.example")];
    assert_eq!(status(&v, &format!("{tp}api/info"), &foreign), 403);
    let own = format!("http://{}", v.addr());
    assert_eq!(
        status(&v, &format!("{tp}api/info"), &[("Origin", &own)]),
        200
    );
    // No route opens a file.
    assert_eq!(status(&v, &format!("{tp}../Cargo.toml"), &[]), 404);
    assert_eq!(status(&v, &format!("{tp}assets/app.js"), &[]), 404);

    assert!(connect(&v, Some("http://attacker.example")).is_err());
    let bad_ws = format!("ws://{}/{}/ws", v.addr(), "f".repeat(32));
    assert!(tungstenite::connect(bad_ws).is_err());
    assert!(connect(&v, Some(&own)).is_ok());
}

#[test]
fn frames_match_direct_renders() {
    let sc = scene();
    let v = start(sc.clone());
    let mut ws = connect(&v, None).unwrap();
    let (w, h) = (96, 80);
    for (seq, (iso, method)) in [(90.0, "lipschitz+"), (140.0, "dda"), (140.0, "lipschitz")]
        .into_iter()
        .enumerate()
    {
        send(&mut ws, &request(seq as u64, iso, w, h, method));
        let f = frame(&mut ws);
        assert_eq!(f.header["seq"], seq as u64);
        assert_eq!(f.header["method"], method);
        assert!(f.header["stats"]["samples_per_ray_hit"].as_f64().unwrap() > 0.0);
        let m: Method = method.parse().unwrap();
        let same = mean_abs_diff(&f.rgb, &reference(&sc, iso, m, w, h, &shading()));
        let other_iso = if iso > 100.0 { 60.0 } else { 160.0 };
        let other = mean_abs_diff(&f.rgb, &reference(&sc, other_iso, m, w, h, &shading()));
        // JPEG at quality 95 moves a few levels; another threshold moves far more.
        assert!(same < 2.5, "{method} iso {iso}: mean difference {same}");
        assert!(other > 4.0 * same, "{method}: other iso {other} vs {same}");
    }

    // The work image: colour-mapped samples per pixel, with the scale's ends.
    let mut r = request(9, 90.0, w, h, "dda");
    r["options"]["work_image"] = json!(true);
    send(&mut ws, &r);
    let f = frame(&mut ws);
    let range = f.header["work_range"].as_array().unwrap();
    assert!(range[0].as_u64().unwrap() <= range[1].as_u64().unwrap());
    assert!(range[1].as_u64().unwrap() > 0);
}

#[test]
fn zoom_and_target_change_the_view() {
    let sc = scene();
    let v = start(sc.clone());
    let mut ws = connect(&v, None).unwrap();
    let base = request(1, 90.0, 64, 64, "lipschitz+");
    send(&mut ws, &base);
    let a = frame(&mut ws).rgb;
    let mut moved = base.clone();
    moved["seq"] = json!(2);
    moved["camera"] = json!({ "zoom": 0.5, "target": [5.0, 5.0, 5.0] });
    send(&mut ws, &moved);
    let b = frame(&mut ws).rgb;
    assert!(mean_abs_diff(&a, &b) > 5.0);
    // Reset to the defaults: the first frame again.
    let mut back = base.clone();
    back["seq"] = json!(3);
    back["camera"] = json!({ "zoom": 1.0 });
    send(&mut ws, &back);
    assert!(mean_abs_diff(&a, &frame(&mut ws).rgb) < 0.5);
}

#[test]
fn malformed_and_oversized_messages_get_errors_and_the_server_keeps_serving() {
    let v = start(scene());
    let mut ws = connect(&v, None).unwrap();
    for bad in [
        json!("not an object"),
        json!({ "seq": 4, "iso": 50 }),
        json!({ "seq": 5, "iso": 50, "size": [100000, 10] }),
        json!({ "seq": 6, "iso": 50, "size": [10, 10], "options": { "method": "magic" } }),
        json!({ "seq": 7, "iso": 50, "size": [10, 10], "camera": { "zoom": -1 } }),
    ] {
        send(&mut ws, &bad);
        let e = error(&mut ws);
        assert!(e["error"].as_str().unwrap().len() > 5, "{e}");
        if let Some(s) = bad.get("seq") {
            assert_eq!(&e["seq"], s);
        }
    }
    ws.send(Message::Text("{{{".into())).unwrap();
    assert!(
        error(&mut ws)["error"]
            .as_str()
            .unwrap()
            .contains("bad frame request")
    );
    ws.send(Message::Binary(vec![1, 2, 3].into())).unwrap();
    assert!(error(&mut ws)["error"].as_str().unwrap().contains("binary"));
    let big = json!({ "seq": 8, "iso": 1, "size": [8, 8], "pad": "x".repeat(20_000) });
    send(&mut ws, &big);
    assert!(error(&mut ws)["error"].as_str().unwrap().contains("larger"));
    send(&mut ws, &request(10, 90.0, 32, 32, "dda"));
    assert_eq!(frame(&mut ws).header["seq"], 10);

    // Far over the limit: the connection is closed, other clients are still served.
    let huge = "x".repeat(1 << 20);
    let _ = ws.send(Message::Text(huge.into()));
    let closed = loop {
        match ws.read() {
            Err(_) | Ok(Message::Close(_)) => break true,
            Ok(_) => continue,
        }
    };
    assert!(closed);
    let mut again = connect(&v, None).unwrap();
    send(&mut again, &request(11, 90.0, 32, 32, "dda"));
    assert_eq!(frame(&mut again).header["seq"], 11);
}

#[test]
fn a_newer_request_replaces_and_cancels_a_stale_one() {
    // Large enough that a 2048 x 2048 `dda` frame takes seconds, so it is still
    // rendering (or still waiting) when the next request arrives.
    let sc = Arc::new(Scene::new(lipvol::generate::blobs_u8([96, 96, 96], 3).unwrap()).unwrap());
    let v = start(sc);
    let mut ws = connect(&v, None).unwrap();
    send(&mut ws, &request(1, 250.0, 2048, 2048, "dda"));
    send(&mut ws, &request(2, 90.0, 48, 48, "lipschitz+"));
    let f = frame(&mut ws);
    assert_eq!(f.header["seq"], 2, "the stale frame must not be sent");
    send(&mut ws, &request(3, 90.0, 40, 40, "lipschitz+"));
    assert_eq!(frame(&mut ws).header["seq"], 3);

    // Several clients: each has its own slot.
    let mut other = connect(&v, None).unwrap();
    send(&mut ws, &request(20, 90.0, 40, 40, "dda"));
    send(&mut other, &request(30, 120.0, 50, 30, "lipschitz"));
    assert_eq!(frame(&mut other).header["seq"], 30);
    assert_eq!(frame(&mut ws).header["seq"], 20);
}

#[test]
fn screenshot_is_the_exact_full_resolution_render() {
    let sc = scene();
    let v = start(sc.clone());
    let (w, h) = (150, 110);
    let q = request(0, 120.0, w, h, "lipschitz+").to_string();
    let url = format!("{}api/screenshot?q={}", v.url(), percent(&q));
    let png_bytes = get(&url);
    let dec = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (w as u32, h as u32));
    let rgb: Vec<u8> = buf[..info.buffer_size()]
        .chunks(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    assert_eq!(
        rgb,
        reference(&sc, 120.0, Method::LipschitzPlus, w, h, &shading())
    );

    let too_big = request(0, 120.0, 9000, 9000, "dda").to_string();
    let status_of = |q: &str| {
        let path = format!("{}api/screenshot?q={}", token_path(&v), percent(q));
        status(&v, &path, &[])
    };
    assert_eq!(status_of(&too_big), 400);
    assert_eq!(status_of("{"), 400);
}

/// With a memory limit, a screenshot that does not fit is refused (400, the limit and the
/// parts named) before it renders; one that fits is the render it always was.
#[test]
fn screenshots_are_held_to_the_memory_limit() {
    let sc = scene();
    let budget = lipvol::budget::MemoryBudget {
        limit_bytes: 4 << 20,
        samples_mapped: false,
    };
    let v = Viewer::start(
        sc.clone(),
        &ViewerConfig {
            budget: Some(lipvol_view::FrameBudget {
                budget,
                option: "--max-memory",
            }),
            ..ViewerConfig::default()
        },
    )
    .unwrap();
    let path = |w: usize, h: usize| {
        let q = request(0, 120.0, w, h, "lipschitz+").to_string();
        format!("{}api/screenshot?q={}", token_path(&v), percent(&q))
    };
    // 1000 x 1000 pixels hold about 22.9 MiB of buffers, more than 4 MiB.
    let refused = raw_get(&v, &path(1000, 1000), &[]);
    assert!(refused.starts_with("HTTP/1.1 400"), "{refused}");
    for needle in [
        "1000 x 1000 frame",
        "image buffers 22.9 MiB",
        "--max-memory 4.0 MiB",
    ] {
        assert!(refused.contains(needle), "{needle:?} not in {refused}");
    }
    let fits = raw_get(&v, &path(150, 110), &[]);
    assert!(fits.starts_with("HTTP/1.1 200"), "{fits}");
}

/// Percent-encodes a query value.
fn percent(s: &str) -> String {
    s.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

#[test]
fn close_stops_the_server() {
    let mut v = start(scene());
    let addr = v.addr();
    let _ws = connect(&v, None).unwrap();
    v.close();
    assert!(TcpStream::connect(addr).is_err());
}

/// Shadows and ambient occlusion from the page's options: the screenshot is exactly the
/// direct render of the same integrator (a key light with shadow rays, occlusion rays), and
/// differs from the plain headlight image; an inexact method is refused for them.
#[test]
fn shadows_and_occlusion_are_the_core_integrators() {
    use lipvol::integrator::{Light, Look, Occlusion};
    use lipvol_view::request::{AO_RADIUS, SHADOW_LIGHT};
    let sc = scene();
    let v = start(sc.clone());
    let (w, h) = (96, 72);
    let mut q = request(0, 120.0, w, h, "lipschitz+");
    q["options"]["shadows"] = json!(true);
    q["options"]["ao"] = json!(4);
    let url = format!("{}api/screenshot?q={}", v.url(), percent(&q.to_string()));
    let dec = png::Decoder::new(std::io::Cursor::new(get(&url)));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let got: Vec<u8> = buf[..info.buffer_size()]
        .chunks(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();

    let prepared = sc.prepare(Method::LipschitzPlus, 120.0).unwrap();
    let camera = Camera::orbit(
        sc.grid(),
        DEFAULT_AZIMUTH,
        DEFAULT_ELEVATION,
        Some(default_distance(sc.grid()).unwrap()),
        Projection::Perspective {
            fov_deg: DEFAULT_FOV,
        },
    )
    .unwrap();
    let look = Look {
        light: Light::Directional(SHADOW_LIGHT),
        shadows: true,
        occlusion: Some(Occlusion {
            rays: 4,
            radius: AO_RADIUS,
        }),
        ..Look::headlight(shading())
    };
    let f = render::render_look(&prepared, &camera, w, h, &look, &Control::default()).unwrap();
    let want: Vec<u8> = f.rgba.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    assert_eq!(got, want);
    let plain = reference(&sc, 120.0, Method::LipschitzPlus, w, h, &shading());
    assert!(
        mean_abs_diff(&got, &plain) > 1.0,
        "shadows and occlusion changed nothing"
    );

    let mut inexact = request(0, 120.0, w, h, "march");
    inexact["options"]["shadows"] = json!(true);
    let path = format!(
        "{}api/screenshot?q={}",
        token_path(&v),
        percent(&inexact.to_string())
    );
    assert_eq!(status(&v, &path, &[]), 400);
}

/// Asserts two RGB images are equal, saying how many pixels differ (not printing them).
fn assert_same(got: &[u8], want: &[u8], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: sizes");
    let differing = got
        .chunks(3)
        .zip(want.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differing, 0, "{what}: {differing} pixels differ");
}

/// The screenshot of a request, RGB.
fn screenshot_rgb(v: &Viewer, q: &Value) -> Vec<u8> {
    let url = format!("{}api/screenshot?q={}", v.url(), percent(&q.to_string()));
    let dec = png::Decoder::new(std::io::Cursor::new(get(&url)));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf[..info.buffer_size()]
        .chunks(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// What `lipvol render` does with its flags, written out here from the core pieces it
/// uses (render_cmd.rs: `--surface ISO:COLOR:OPACITY` -> `Look::styled`, the clip and
/// colour flags -> `ClipColorOptions::apply` with the range the flags give, `--colorbar`
/// -> `draw_colorbar`), at the page's default camera: RGB.
fn cli_style_render(
    scene: &Scene,
    method: Method,
    surfaces: &[(f64, [u8; 3], f64)],
    options: lipvol::look_options::ClipColorOptions,
    colorbar: Option<&str>,
    w: usize,
    h: usize,
) -> Vec<u8> {
    use lipvol::integrator::{Light, Look};
    let isos: Vec<f64> = surfaces.iter().map(|s| s.0).collect();
    let prepared = scene
        .prepare_set(method, &isos, &lipvol::method::MethodOptions::default())
        .unwrap();
    let styles: Vec<(f64, Option<[f64; 3]>, f64)> = surfaces
        .iter()
        .map(|&(iso, c, a)| (iso, Some(c.map(|x| x as f64 / 255.0)), a))
        .collect();
    // One opaque surface is `--iso`: no styles (the headlight image).
    let styles = if styles.len() == 1 && styles[0].2 == 1.0 {
        Vec::new()
    } else {
        styles
    };
    let mut look = Look::styled(shading(), &styles, Light::Headlight, false, None, 1);
    let bar = options.apply(&mut look, scene.volume()).unwrap();
    look.check(&prepared).unwrap();
    let camera = CameraSpec::default().camera(scene.grid()).unwrap();
    let mut f = render::render_look(&prepared, &camera, w, h, &look, &Control::default()).unwrap();
    if let Some(what) = colorbar {
        let b = bar.expect("a colour bar needs a scale");
        lipvol_plot::draw_colorbar(
            std::path::Path::new("x.png"),
            &mut f.rgba,
            (w, h),
            b.map,
            b.range,
            what,
        )
        .unwrap();
    }
    f.rgba.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

use lipvol::colormap::Colormap;
use lipvol::integrator::Solid;
use lipvol::look_options::ClipColorOptions;
use lipvol::surface_color::ColorSource;
use lipvol_view::request::CameraSpec;

const INNER: [u8; 3] = [60, 160, 220];

/// Several surfaces with transparency: the page's slider surface at opacity 0.5 with an
/// opaque inner surface is `--surface 90:COLOR:0.5 --surface 150:INNER`, pixel for pixel;
/// the frame header says what the server drew, and the inner surface shows through.
#[test]
fn surfaces_with_opacity_are_the_cli_composite() {
    let sc = scene();
    let v = start(sc.clone());
    let (w, h) = (96, 72);
    let mut q = request(0, 90.0, w, h, "lipschitz+");
    q["options"]["opacity"] = json!(0.5);
    q["options"]["surfaces"] = json!([{ "iso": 150.0, "color": INNER, "opacity": 1.0 }]);
    let got = screenshot_rgb(&v, &q);
    let surfaces = [(90.0, COLOR, 0.5), (150.0, INNER, 1.0)];
    let want = cli_style_render(
        &sc,
        Method::LipschitzPlus,
        &surfaces,
        ClipColorOptions::default(),
        None,
        w,
        h,
    );
    assert_same(&got, &want, "composite");
    // ... and the same image from `dda` (every exact method answers the same crossings).
    let mut by_dda = q.clone();
    by_dda["options"]["method"] = json!("dda");
    assert_same(&screenshot_rgb(&v, &by_dda), &got, "dda");
    let plain = reference(&sc, 90.0, Method::LipschitzPlus, w, h, &shading());
    assert!(
        mean_abs_diff(&got, &plain) > 2.0,
        "the composite is the plain image"
    );

    // Over the socket: the header counts the surfaces drawn.
    let mut ws = connect(&v, None).unwrap();
    q["seq"] = json!(5);
    send(&mut ws, &q);
    let f = frame(&mut ws);
    assert_eq!(f.header["surfaces"], 2);
    assert_eq!(f.header["clip_planes"], 0);
    assert!(f.header.get("color_scale").is_none());
    assert!(mean_abs_diff(&f.rgb, &want) < 2.5);
}

/// A clip plane and a clip box with caps: `--clip-plane 1,0,0,20 --clip-box ... --caps
/// --colormap magma`; the plane cuts the image and the caps draw the cut faces.
#[test]
fn clip_planes_box_and_caps_are_the_cli_clip() {
    let sc = scene();
    let v = start(sc.clone());
    let (w, h) = (96, 72);
    let mut q = request(0, 90.0, w, h, "lipschitz+");
    q["options"]["clip_planes"] = json!([[1.0, 0.0, 0.0, 20.0]]);
    q["options"]["clip_box"] = json!([2.0, 2.0, 2.0, 38.0, 33.0, 29.0]);
    q["options"]["caps"] = json!("above");
    q["options"]["colormap"] = json!("magma");
    let got = screenshot_rgb(&v, &q);
    let options = ClipColorOptions {
        planes: vec![([1.0, 0.0, 0.0], 20.0)],
        clip_box: Some(([2.0, 2.0, 2.0], [38.0, 33.0, 29.0])),
        caps: Some(Solid::Above),
        colormap: Some(Colormap::Magma),
        ..ClipColorOptions::default()
    };
    let want = cli_style_render(
        &sc,
        Method::LipschitzPlus,
        &[(90.0, COLOR, 1.0)],
        options,
        None,
        w,
        h,
    );
    assert_same(&got, &want, "clip");
    let mut by_dda = q.clone();
    by_dda["options"]["method"] = json!("dda");
    assert_same(&screenshot_rgb(&v, &by_dda), &got, "dda");

    // Without caps the cut is open: a different image, and both differ from no clip.
    let mut open = q.clone();
    open["options"]["caps"] = Value::Null;
    let open_rgb = screenshot_rgb(&v, &open);
    let plain = reference(&sc, 90.0, Method::LipschitzPlus, w, h, &shading());
    assert!(
        mean_abs_diff(&open_rgb, &plain) > 2.0,
        "the clip changed nothing"
    );
    assert!(
        mean_abs_diff(&open_rgb, &got) > 1.0,
        "the caps changed nothing"
    );

    let mut ws = connect(&v, None).unwrap();
    q["seq"] = json!(3);
    send(&mut ws, &q);
    let f = frame(&mut ws);
    assert_eq!(f.header["clip_planes"], 7, "one plane and the box's six");
    let (lo, hi) = sc.volume().value_range();
    assert_eq!(
        f.header["color_scale"],
        json!({ "colormap": "magma", "range": [lo, hi] })
    );
}

/// Colour by the gradient magnitude over its own range with a colour bar, and by the value
/// over a given range: `--color-by gradient --colormap turbo --colorbar` and `--color-by
/// value --color-range 60,200` (with a composite and a clip plane).
#[test]
fn colour_by_is_the_cli_colour() {
    let sc = scene();
    let v = start(sc.clone());
    let (w, h) = (120, 90);
    let mut q = request(0, 120.0, w, h, "lipschitz+");
    q["options"]["color_by"] = json!("gradient");
    q["options"]["colormap"] = json!("turbo");
    q["options"]["colorbar"] = json!(true);
    let got = screenshot_rgb(&v, &q);
    let options = ClipColorOptions {
        color_by: Some(ColorSource::Gradient),
        colormap: Some(Colormap::Turbo),
        ..ClipColorOptions::default()
    };
    let want = cli_style_render(
        &sc,
        Method::LipschitzPlus,
        &[(120.0, COLOR, 1.0)],
        options.clone(),
        Some("gradient"),
        w,
        h,
    );
    assert_same(&got, &want, "gradient");
    let plain = reference(&sc, 120.0, Method::LipschitzPlus, w, h, &shading());
    assert!(
        mean_abs_diff(&got, &plain) > 5.0,
        "colour by changed nothing"
    );
    // The gradient's range is the core's own (computed once by the server, the same value).
    let mut look = lipvol::integrator::Look::headlight(shading());
    let scale = options.apply(&mut look, sc.volume()).unwrap().unwrap();
    let mut ws = connect(&v, None).unwrap();
    q["seq"] = json!(1);
    send(&mut ws, &q);
    let f = frame(&mut ws);
    assert_eq!(
        f.header["color_scale"],
        json!({ "colormap": "turbo", "range": [scale.range.0, scale.range.1] })
    );
    assert!(scale.range.1 > 0.0);

    let mut q2 = request(0, 90.0, w, h, "lipschitz");
    q2["options"]["color_by"] = json!("value");
    q2["options"]["color_range"] = json!([60.0, 200.0]);
    q2["options"]["opacity"] = json!(0.4);
    q2["options"]["surfaces"] = json!([{ "iso": 160.0, "color": INNER }]);
    q2["options"]["clip_planes"] = json!([[0.0, -1.0, 0.0, -10.0]]);
    let got2 = screenshot_rgb(&v, &q2);
    let options2 = ClipColorOptions {
        planes: vec![([0.0, -1.0, 0.0], -10.0)],
        color_by: Some(ColorSource::Value),
        range: Some((60.0, 200.0)),
        ..ClipColorOptions::default()
    };
    let want2 = cli_style_render(
        &sc,
        Method::Lipschitz,
        &[(90.0, COLOR, 0.4), (160.0, INNER, 1.0)],
        options2,
        None,
        w,
        h,
    );
    assert_same(&got2, &want2, "value");
}

/// Bad surfaces, clip and colour options: an error that names the option, over the socket
/// (with the seq) and from the screenshot endpoint; the server keeps serving.
#[test]
fn bad_look_options_are_refused_with_the_reason() {
    let v = start(scene());
    let mut ws = connect(&v, None).unwrap();
    let nine: Vec<Value> = (0..8)
        .map(|i| json!({ "iso": 100.0 + i as f64, "color": INNER }))
        .collect();
    let cases: Vec<(Value, &str)> = vec![
        (json!({ "surfaces": nine }), "at most 8"),
        (json!({ "opacity": 0.0 }), "opacity 0 must be in (0, 1]"),
        (
            json!({ "surfaces": [{ "iso": 120, "color": INNER, "opacity": 1.5 }] }),
            "surface #2: opacity 1.5",
        ),
        (
            json!({ "surfaces": [{ "iso": 90, "color": INNER }] }),
            "given twice",
        ),
        (
            json!({ "surfaces": [{ "iso": 120, "color": [300, 0, 0] }] }),
            "bad frame request",
        ),
        (
            json!({ "clip_planes": [[1, 0, 0, 1], [0, 0, 0, 1]] }),
            "clip plane #2",
        ),
        (json!({ "clip_planes": vec![[1, 0, 0, 5]; 7] }), "at most 6"),
        (json!({ "clip_planes": [[1, 0, 0]] }), "bad frame request"),
        (json!({ "clip_box": [10, 0, 0, 5, 30, 30] }), "clip box"),
        (json!({ "caps": "above" }), "caps"),
        (json!({ "caps": "sideways" }), "unknown variant"),
        (json!({ "colorbar": true }), "colour bar"),
        (
            json!({ "color_by": "value", "color_range": [5, 1] }),
            "colour range",
        ),
        (json!({ "colormap": "jet" }), "unknown colormap 'jet'"),
        (json!({ "color_by": "density" }), "unknown variant"),
        (
            json!({ "method": "march", "opacity": 0.5 }),
            "need an exact method",
        ),
    ];
    for (i, (options, want)) in cases.iter().enumerate() {
        let mut r = request(100 + i as u64, 90.0, 16, 16, "lipschitz+");
        for (k, val) in options.as_object().unwrap() {
            r["options"][k] = val.clone();
        }
        send(&mut ws, &r);
        let e = error(&mut ws);
        let msg = e["error"].as_str().unwrap();
        assert!(msg.contains(want), "{options}: '{msg}' lacks '{want}'");
        assert_eq!(e["seq"], 100 + i as u64);
        let path = format!(
            "{}api/screenshot?q={}",
            token_path(&v),
            percent(&r.to_string())
        );
        assert_eq!(status(&v, &path, &[]), 400, "{options}");
    }
    send(&mut ws, &request(200, 90.0, 16, 16, "dda"));
    assert_eq!(frame(&mut ws).header["seq"], 200);
}

/// A colour bar on frames from 1 x 1 up (previews are small): a frame each time, with the
/// bar's strip drawn over the right edge of the wider ones.
#[test]
fn colour_bars_on_tiny_frames() {
    let sc = scene();
    let v = start(sc);
    let mut ws = connect(&v, None).unwrap();
    for (seq, (w, h)) in [(1, 1), (3, 2), (40, 8), (64, 48)].into_iter().enumerate() {
        let mut r = request(seq as u64, 120.0, w, h, "lipschitz+");
        r["options"]["color_by"] = json!("value");
        r["options"]["colorbar"] = json!(true);
        send(&mut ws, &r);
        let f = frame(&mut ws);
        assert_eq!(f.header["seq"], seq as u64);
        assert_eq!(f.rgb.len(), w * h * 3);
    }
}
