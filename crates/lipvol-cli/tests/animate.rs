//! `lipvol animate`: a threshold sweep's first and last frames are `render`'s images at
//! those iso-values with the same camera; a turntable's frame 0 is `render`'s default view
//! at the same distance; GIF, APNG and a directory hold the asked number of frames; bad
//! options exit 2 and leave nothing.

use std::path::Path;
use std::process::{Command, Output};

fn lipvol(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(args)
        .output()
        .expect("run lipvol")
}

fn ok(args: &[&str]) -> String {
    let out = lipvol(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn read_png(path: &Path) -> Vec<u8> {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    buf
}

/// Every frame of an APNG.
fn apng_frames(path: &Path) -> Vec<Vec<u8>> {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut r = dec.read_info().unwrap();
    let n = r.info().animation_control().unwrap().num_frames;
    (0..n)
        .map(|_| {
            let mut buf = vec![0; r.output_buffer_size().unwrap()];
            let info = r.next_frame(&mut buf).unwrap();
            buf.truncate(info.buffer_size());
            buf
        })
        .collect()
}

#[test]
fn sweep_and_turntable_frames_are_renders() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let vol = d("s.nrrd");
    ok(&["gen", "sphere", "--size", "32", "-o", &vol]);
    // A sweep: frame 0 and the last are the renders at A and B, the camera of A's framing.
    ok(&[
        "animate",
        &vol,
        "--iso-sweep",
        "100:200",
        "--frames",
        "3",
        "--size",
        "40x30",
        "-o",
        &d("sweep.png"),
        "-q",
    ]);
    let frames = apng_frames(Path::new(&d("sweep.png")));
    assert_eq!(frames.len(), 3);
    let stderr = ok(&[
        "render",
        &vol,
        "--iso",
        "100",
        "--size",
        "40x30",
        "-o",
        &d("a.png"),
    ]);
    assert_eq!(frames[0], read_png(Path::new(&d("a.png"))));
    // The camera `render` chose for A, repeated for B.
    let camera = stderr
        .lines()
        .find_map(|l| l.trim().strip_prefix("camera: "))
        .expect("camera line")
        .to_string();
    let mut args: Vec<String> = [
        "render",
        &vol,
        "--iso",
        "200",
        "--size",
        "40x30",
        "-o",
        &d("b.png"),
        "-q",
    ]
    .map(String::from)
    .to_vec();
    args.extend(camera.split_whitespace().map(String::from));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&refs);
    assert_eq!(frames[2], read_png(Path::new(&d("b.png"))));
    assert_ne!(frames[0], frames[2]);

    // A turntable into a directory: 4 frames, the first is the default view.
    ok(&[
        "animate",
        &vol,
        "--iso",
        "150",
        "--frames",
        "4",
        "--size",
        "40x30",
        "-o",
        &format!("{}/", d("turn")),
        "-q",
    ]);
    let names: Vec<String> = (0..4).map(|k| format!("frame_{k:04}.png")).collect();
    for n in &names {
        assert!(dir.path().join("turn").join(n).is_file(), "{n}");
    }
    assert!(!dir.path().join("turn").join("frame_0004.png").exists());
    ok(&[
        "render",
        &vol,
        "--iso",
        "150",
        "--size",
        "40x30",
        "-o",
        &d("t0.png"),
        "-q",
    ]);
    let f0 = read_png(&dir.path().join("turn").join(&names[0]));
    assert_eq!(f0, read_png(Path::new(&d("t0.png"))));
    assert_ne!(f0, read_png(&dir.path().join("turn").join(&names[1])));

    // GIF: 4 frames of the size asked.
    ok(&[
        "animate",
        &vol,
        "--iso",
        "150",
        "--frames",
        "4",
        "--size",
        "40x30",
        "-o",
        &d("turn.gif"),
        "-q",
    ]);
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts
        .read_info(std::fs::File::open(d("turn.gif")).unwrap())
        .unwrap();
    assert_eq!((dec.width(), dec.height()), (40, 30));
    let mut count = 0;
    while dec.read_next_frame().unwrap().is_some() {
        count += 1;
    }
    assert_eq!(count, 4);
}

#[test]
fn bad_animations_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let vol = d("s.nrrd");
    ok(&["gen", "sphere", "--size", "16", "-o", &vol]);
    for args in [
        vec!["--iso", "50", "--frames", "0", "-o", "x.gif"],
        vec!["--iso", "50", "-o", "x.jpg"],
        vec!["--iso", "50", "--iso-sweep", "1:2", "-o", "x.gif"],
        vec!["--iso-sweep", "1", "-o", "x.gif"],
        vec!["--iso", "50", "--eye", "1,2,3", "-o", "x.gif"],
    ] {
        let mut all = vec!["animate", vol.as_str(), "--size", "8", "-q"];
        let out_name = d(args[args.len() - 1]);
        all.extend(&args[..args.len() - 1]);
        all.push(&out_name);
        let out = lipvol(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!String::from_utf8_lossy(&out.stderr).is_empty());
        assert!(!Path::new(&out_name).exists(), "{args:?} left {out_name}");
    }
}
