//! `--scene FILE`: a TOML or JSON file of long options renders bit for bit what the same
//! flags render; the command line overrides single values and adds to lists; bad files are
//! refused with exit code 2, a message naming the file, the key and what is expected, and
//! no output written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn lobster() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/lobster.nrrd")
        .to_str()
        .unwrap()
        .to_string()
}

fn lipvol(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(args)
        .output()
        .expect("run lipvol")
}

/// Renders the lobster with `args` into `dir/name` and returns the image's bytes.
fn render(dir: &Path, name: &str, args: &[&str]) -> Vec<u8> {
    let out = dir.join(name);
    let lob = lobster();
    let mut all = vec!["render", lob.as_str(), "-q", "-o", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = lipvol(&all);
    assert!(
        o.status.success(),
        "render {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read(out).unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The flags every equality test uses: two composited surfaces, a light with shadows, AO,
/// a clip plane with a negative component (a value starting with `-`), a colormap.
const FLAGS: [&str; 18] = [
    "--surface",
    "40:#e0c090:0.5",
    "--surface",
    "120:#ff0000:0.4",
    "--light",
    "1,-1,2",
    "--shadows",
    "--ao",
    "2,4",
    "--clip-plane",
    "-1,0,0,-60",
    "--size",
    "40x32",
    "--color-by",
    "value",
    "--colormap",
    "magma",
    "--caps",
];

const TOML: &str = r##"
surface = ["40:#e0c090:0.5", "120:#ff0000:0.4"]
light = "1,-1,2"
shadows = true
ao = "2,4"
clip-plane = ["-1,0,0,-60"]
size = "40x32"
color-by = "value"
colormap = "magma"
caps = true
quiet = false
"##;

const JSON: &str = r##"{
  "surface": ["40:#e0c090:0.5", "120:#ff0000:0.4"],
  "light": "1,-1,2",
  "shadows": true,
  "ao": "2,4",
  "clip-plane": "-1,0,0,-60",
  "size": "40x32",
  "color-by": "value",
  "colormap": "magma",
  "caps": true
}"##;

#[test]
fn scene_file_renders_what_the_flags_render() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let flags = render(d, "flags.png", &FLAGS);
    let toml = write(d, "s.toml", TOML);
    let json = write(d, "s.json", JSON);
    let from_toml = render(d, "toml.png", &["--scene", toml.to_str().unwrap()]);
    let scene_eq = format!("--scene={}", json.display());
    let from_json = render(d, "json.png", &[&scene_eq]);
    assert!(
        from_toml == flags,
        "the TOML scene's image differs from the flags'"
    );
    assert!(
        from_json == flags,
        "the JSON scene's image differs from the flags'"
    );
    // A different scene gives a different image: the file is read at all.
    let other = write(
        d,
        "o.toml",
        &TOML.replace("120:#ff0000:0.4", "90:#00ff00:0.4"),
    );
    let from_other = render(d, "other.png", &["--scene", other.to_str().unwrap()]);
    assert!(from_other != flags);
}

#[test]
fn command_line_overrides_values_and_adds_to_lists() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = write(
        d,
        "s.toml",
        "surface = [\"40:#e0c090:0.5\"]\nsize = \"40x32\"\nshadows = true\nlight = \"1,1,1\"\n",
    );
    let s = scene.to_str().unwrap();
    // Single values: the command line's `--size`, `--light` win; `--shadows` given twice
    // (file and flag) is no error. Lists: the flag's surface comes after the file's.
    let got = render(
        d,
        "a.png",
        &[
            "--scene",
            s,
            "--size",
            "24x20",
            "--light=0,0,1",
            "--shadows",
            "--surface",
            "120:#ff0000:0.5",
        ],
    );
    let want = render(
        d,
        "b.png",
        &[
            "--surface",
            "40:#e0c090:0.5",
            "--surface",
            "120:#ff0000:0.5",
            "--size",
            "24x20",
            "--light",
            "0,0,1",
            "--shadows",
        ],
    );
    assert!(got == want, "the overridden scene's image differs");
}

/// Runs `render --scene FILE` on a file holding `text` and checks the refusal.
fn refused(name: &str, text: Option<&str>, wants: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    if let Some(t) = text {
        std::fs::write(&path, t).unwrap();
    }
    let out = dir.path().join("out.png");
    let lob = lobster();
    let o = lipvol(&[
        "render",
        &lob,
        "--scene",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(err.contains(name), "{name}: the file is not named: {err}");
    for w in wants {
        assert!(err.contains(w), "{name}: '{w}' missing from: {err}");
    }
    assert!(!out.exists(), "{name}: an output was left");
}

#[test]
fn bad_scene_files_are_refused() {
    refused("gone.toml", None, &["cannot read"]);
    refused("s.yaml", Some("ao: 1"), &["extension", ".toml or .json"]);
    refused("s1.toml", Some("ao = ["), &["not valid TOML", "line 1"]);
    refused("s2.json", Some("{\"ao\": "), &["not valid JSON"]);
    refused("s3.json", Some("[1, 2]"), &["JSON object"]);
    refused(
        "s4.toml",
        Some("shadow = true"),
        &["unknown key 'shadow'", "lipvol render", "shadows"],
    );
    refused(
        "s5.toml",
        Some("ao = true"),
        &["key 'ao'", "expected a string or a number", "got a boolean"],
    );
    refused(
        "s6.toml",
        Some("shadows = \"yes\""),
        &["key 'shadows'", "expected true or false", "got a string"],
    );
    refused(
        "s7.json",
        Some("{\"surface\": [40, [50]]}"),
        &[
            "key 'surface'",
            "a list of strings or numbers",
            "a list holding a list",
        ],
    );
    refused(
        "s8.toml",
        Some("[camera]\neye = \"1,2,3\"\n"),
        &["unknown key 'camera'"],
    );
    refused(
        "s9.toml",
        Some("size = { w = 3 }"),
        &["key 'size'", "got a table"],
    );
    refused(
        "s10.toml",
        Some("scene = \"x.toml\""),
        &["unknown key 'scene'"],
    );
    // A value of the right type that the option's parser refuses: clap's message, and
    // where it came from.
    refused(
        "s11.toml",
        Some("ao = \"x\""),
        &["--ao", "not a whole number", "key 'ao'"],
    );
}

#[test]
fn trace_takes_a_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rays = d.join("rays.npy");
    let r = [
        60.0, 60.0, -10.0, 0.0, 0.0, 1.0, 30.0, 70.0, -10.0, 0.1, 0.0, 1.0f64,
    ];
    lipvol_io::write_npy_f64(&rays, &[2, 6], &r).unwrap();
    let scene = write(
        d,
        "t.json",
        "{\"iso\": \"40,90\", \"all-crossings\": true, \"clip-plane\": [\"-1,0,0,-20\"]}",
    );
    let lob = lobster();
    let run = |out: &str, extra: &[&str]| {
        let mut a = vec![
            "trace",
            lob.as_str(),
            "--rays",
            rays.to_str().unwrap(),
            "-q",
            "--out",
            out,
        ];
        a.extend_from_slice(extra);
        let o = lipvol(&a);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(out).unwrap()
    };
    let a = d.join("a.npy");
    let b = d.join("b.npy");
    let from_scene = run(a.to_str().unwrap(), &["--scene", scene.to_str().unwrap()]);
    let from_flags = run(
        b.to_str().unwrap(),
        &[
            "--iso",
            "40,90",
            "--all-crossings",
            "--clip-plane=-1,0,0,-20",
        ],
    );
    assert!(from_scene == from_flags);
}
