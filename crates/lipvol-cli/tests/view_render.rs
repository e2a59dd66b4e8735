//! `lipvol view` and `lipvol render` give the same image for the same options: the
//! viewer's screenshot of a frame request with several surfaces, clip planes, caps and
//! colour by the field, against `lipvol render` with the equivalent flags, pixel for pixel.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::{Child, Command, Stdio};

struct Served {
    child: Child,
    url: String,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn lobster() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/lobster.nrrd")
        .to_str()
        .unwrap()
        .to_string()
}

fn serve() -> Served {
    let mut child = Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(["view", &lobster(), "--port", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("run lipvol view");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    Served {
        child,
        url: line.trim().to_string(),
    }
}

/// A GET of `path` under the URL's token: status code and body.
fn get(s: &Served, path: &str) -> (u16, Vec<u8>) {
    let rest = s.url.strip_prefix("http://").expect("an http URL");
    let (host, token) = rest.split_once('/').unwrap();
    let mut c = std::net::TcpStream::connect(host).unwrap();
    write!(
        c,
        "GET /{token}{path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut out = Vec::new();
    c.read_to_end(&mut out).unwrap();
    let end = out.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
    let head = String::from_utf8_lossy(&out[..end]).into_owned();
    let code = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    (code, out[end + 4..].to_vec())
}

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

fn rgb_of_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let rgb = buf[..info.buffer_size()]
        .chunks(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, rgb)
}

#[test]
fn a_view_and_its_render_command_give_the_same_image() {
    let s = serve();
    let (code, info) = get(&s, "api/info");
    assert_eq!(code, 200);
    let info = String::from_utf8(info).unwrap();
    // The orbit radius as the server wrote it (the shortest decimal of the f64, which
    // `--distance` reads back exactly).
    let distance = info
        .split("\"default_distance\":")
        .nth(1)
        .unwrap()
        .split([',', '}'])
        .next()
        .unwrap()
        .to_string();
    let (w, h) = (160, 120);
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str]); 3] = [
        (
            r#""opacity": 0.5, "surfaces": [{"iso": 100, "color": [95, 168, 211], "opacity": 1}]"#,
            &["--surface", "40:#c87850:0.5", "--surface", "100:#5fa8d3:1"],
        ),
        (
            r#""clip_planes": [[1, 0, 0, 150], [0, 0, -1, -10]], "caps": "above", "colormap": "magma""#,
            &[
                "--iso",
                "40",
                "--color",
                "#c87850",
                "--clip-plane",
                "1,0,0,150",
                "--clip-plane",
                "0,0,-1,-10",
                "--caps",
                "above",
                "--colormap",
                "magma",
            ],
        ),
        (
            r#""opacity": 0.6, "surfaces": [{"iso": 90, "color": [224, 122, 95], "opacity": 1}],
               "clip_box": [10, 20, 5, 250, 300, 60], "color_by": "gradient", "colormap": "turbo",
               "color_range": [0, 40], "colorbar": true"#,
            &[
                "--surface",
                "40:#c87850:0.6",
                "--surface",
                "90:224,122,95",
                "--clip-box",
                "10,20,5,250,300,60",
                "--color-by",
                "gradient",
                "--colormap",
                "turbo",
                "--color-range",
                "0,40",
                "--colorbar",
            ],
        ),
    ];
    for (i, (options, flags)) in cases.iter().enumerate() {
        let q = format!(
            r#"{{"seq": 0, "iso": 40, "size": [{w}, {h}],
                 "options": {{"method": "lipschitz+", "color": [200, 120, 80], {options}}}}}"#
        );
        let (code, png) = get(&s, &format!("api/screenshot?q={}", percent(&q)));
        assert_eq!(code, 200, "{options}: {}", String::from_utf8_lossy(&png));
        let out = dir.path().join(format!("case{i}.png"));
        let size = format!("{w}x{h}");
        let mut args = vec![
            "render",
            &lobster(),
            "-o",
            out.to_str().unwrap(),
            "--size",
            &size,
            "--method",
            "lipschitz+",
            "--azimuth",
            "-90",
            "--elevation",
            "55",
            "--distance",
            &distance,
            "--quiet",
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
        args.extend(flags.iter().map(|f| f.to_string()));
        let o = Command::new(env!("CARGO_BIN_EXE_lipvol"))
            .args(&args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let (vw, vh, view_rgb) = rgb_of_png(&png);
        let (rw, rh, render_rgb) = rgb_of_png(&std::fs::read(&out).unwrap());
        assert_eq!((vw, vh), (rw, rh));
        let differing = view_rgb
            .chunks(3)
            .zip(render_rgb.chunks(3))
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(differing, 0, "{flags:?}: {differing} pixels differ");
    }
}
