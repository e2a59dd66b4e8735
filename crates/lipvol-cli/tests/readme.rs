//! Every example command in README.md works: each `lipvol ...` line of its ```sh blocks
//! is run, in order, against the built binary in a temporary directory (with `data/`
//! linked in and small stand-ins for the files the README names but does not ship), and
//! must exit 0 without a warning and write the outputs it names. A line that is not run
//! is listed in [`NOT_RUN`] with the reason; the README's `info` excerpt must be what
//! `info` prints.

use std::path::{Path, PathBuf};
use std::process::Command;

const README: &str = include_str!("../../../README.md");
const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// Shell lines of the README that are deliberately not run (after joining `\`
/// continuations and dropping comments), each with the reason.
const NOT_RUN: [(&str, &str); 4] = [
    (
        "./scripts/test.sh",
        "the whole test suite, of which this test is a part",
    ),
    (
        "lipvol view data/lobster.nrrd --open",
        "a server that runs until stopped and opens a browser (cli.rs tests `view`)",
    ),
    (
        "lipvol view data/lobster.nrrd",
        "a server that runs until stopped (cli.rs tests `view`)",
    ),
    (
        "lipvol bench --suite paper --json bench.json",
        "minutes of timing runs (cli.rs tests `bench` on a small suite)",
    ),
];

/// Commands run at a smaller image size than the README gives (`--size` appended), with
/// the reason: every option is still parsed and used, on fewer pixels.
const SMALLER: [(&str, &str, &str); 1] = [(
    "--ao 16,6 --spp 2",
    "--size 128x128",
    "16 occlusion rays and a shadow ray per sample, 4 samples per pixel: over a minute at \
     512 x 512 on two loaded cores, a few seconds at 128 x 128",
)];

/// The README's shell commands: fenced ```sh blocks, `\` continuations joined, comments
/// (a `#` that starts a word) dropped, blank lines skipped. Each comes with its comment
/// when that is a message the command prints (`# lipvol: --iso p99 resolved to 137`).
fn shell_lines(text: &str) -> Vec<(String, Option<String>)> {
    let mut out = Vec::new();
    let mut in_sh = false;
    let mut pending = String::new();
    let mut message = None;
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with("```") {
            in_sh = !in_sh && t == "```sh";
            continue;
        }
        if !in_sh {
            continue;
        }
        let (code, comment) = split_comment(t);
        if let Some(c) = comment.filter(|c| c.starts_with("lipvol: ")) {
            message = Some(c.to_string());
        }
        if let Some(head) = code.strip_suffix('\\') {
            pending.push_str(head);
            pending.push(' ');
            continue;
        }
        pending.push_str(code);
        let joined = pending.split_whitespace().collect::<Vec<_>>().join(" ");
        pending.clear();
        if !joined.is_empty() {
            out.push((joined, message.take()));
        }
        message = None;
    }
    out
}

/// `line` split at a shell comment: a `#` at the start of a word (a `#` inside a word, as
/// in `30:#4080ff`, is part of it). The comment is returned without the `#`.
fn split_comment(line: &str) -> (&str, Option<&str>) {
    let b = line.as_bytes();
    for i in 0..b.len() {
        if b[i] == b'#' && (i == 0 || b[i - 1].is_ascii_whitespace()) {
            return (line[..i].trim_end(), Some(line[i + 1..].trim()));
        }
    }
    (line, None)
}

/// Files the README's examples read that are not shipped: small volumes with values the
/// examples' iso-values cross, and rays through the lobster.
fn write_stand_ins(dir: &Path, lipvol: &Path) {
    // scan.npy (iso 300): a ball of radius ~14 in 40 x 36 x 32.
    let (nx, ny, nz) = (40usize, 36usize, 32usize);
    let scan: Vec<f32> = radii([nx, ny, nz], [20.0, 18.0, 16.0])
        .map(|r| (1000.0 - 50.0 * r) as f32)
        .collect();
    lipvol_io::write_npy_f32(dir.join("scan.npy"), &[nz, ny, nx], &scan).expect("scan.npy");
    for out in ["scan.nii.gz", "scan.mha"] {
        let o = Command::new(lipvol)
            .current_dir(dir)
            .args(["convert", "scan.npy", out])
            .output()
            .expect("convert");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // vol.raw: 256 x 256 x 128 big-endian uint16 (iso 900), a ball of radius ~110.
    let raw: Vec<u8> = radii([256, 256, 128], [128.0, 128.0, 64.0])
        .flat_map(|r| ((2000.0 - 10.0 * r).max(0.0) as u16).to_be_bytes())
        .collect();
    std::fs::write(dir.join("vol.raw"), raw).expect("vol.raw");
    // rays.npy: straight down through the lobster's middle, and one that misses.
    let rays: [[f64; 6]; 3] = [
        [150.0, 160.0, -50.0, 0.0, 0.0, 1.0],
        [120.0, 180.0, 150.0, 0.0, 0.1, -1.0],
        [-50.0, -50.0, -50.0, -1.0, 0.0, 0.0],
    ];
    lipvol_io::write_npy_f64(dir.join("rays.npy"), &[3, 6], rays.as_flattened()).expect("rays");
    // big.npy (float32, iso 90): a ball of radius ~11 in 32^3, memory-mapped by the examples.
    let n = 32usize;
    let big: Vec<f32> = radii([n; 3], [16.0; 3])
        .map(|r| (200.0 - 10.0 * r) as f32)
        .collect();
    lipvol_io::write_npy_f32(dir.join("big.npy"), &[n, n, n], &big).expect("big.npy");
    // ct/ (a DICOM directory of two series, written by pydicom) and stack/ (TIFF slices
    // written by tifffile): the reader tests' fixtures.
    let fixtures = Path::new(ROOT).join("crates/lipvol-io/tests/fixtures");
    std::os::unix::fs::symlink(fixtures.join("dicom/series"), dir.join("ct")).expect("ct/");
    std::os::unix::fs::symlink(fixtures.join("tiff/slices"), dir.join("stack")).expect("stack/");
}

/// The distance of every sample `(i, j, k)` of a `dims` grid from `centre`, x fastest.
fn radii(dims: [usize; 3], centre: [f64; 3]) -> impl Iterator<Item = f64> {
    (0..dims[2]).flat_map(move |k| {
        (0..dims[1]).flat_map(move |j| {
            (0..dims[0]).map(move |i| {
                ((i as f64 - centre[0]).powi(2)
                    + (j as f64 - centre[1]).powi(2)
                    + (k as f64 - centre[2]).powi(2))
                .sqrt()
            })
        })
    })
}

/// The outputs a command names (`-o`, `--out`, `--depth`, `--stats`, `--json`, and
/// `convert`'s and `gen`'s last argument).
fn named_outputs(words: &[&str]) -> Vec<String> {
    let mut out = Vec::new();
    for w in words.windows(2) {
        if matches!(
            w[0],
            "-o" | "--output" | "--out" | "--depth" | "--stats" | "--json" | "--work-image"
        ) {
            out.push(w[1].to_string());
        }
    }
    if words.get(1) == Some(&"convert") {
        out.push(words[words.len() - 1].to_string());
    }
    out
}

#[test]
fn every_readme_command_runs() {
    let lipvol = PathBuf::from(env!("CARGO_BIN_EXE_lipvol"));
    let dir = tempfile::tempdir().expect("tmp");
    std::os::unix::fs::symlink(Path::new(ROOT).join("data"), dir.path().join("data"))
        .expect("link data/");
    // The README's scene file example.
    std::os::unix::fs::symlink(
        Path::new(ROOT).join("examples"),
        dir.path().join("examples"),
    )
    .expect("link examples/");
    write_stand_ins(dir.path(), &lipvol);

    let commands = shell_lines(README);
    let lines: Vec<String> = commands.iter().map(|(l, _)| l.clone()).collect();
    assert!(
        lines.len() >= 15,
        "the README's commands were not found: {lines:?}"
    );
    for (part, _, why) in SMALLER {
        assert!(
            lines.iter().any(|l| l.contains(part)),
            "SMALLER lists '{part}' ({why}), which the README no longer has"
        );
    }
    for (skipped, why) in NOT_RUN {
        assert!(
            lines.iter().any(|l| l == skipped),
            "NOT_RUN lists '{skipped}' ({why}), which the README no longer has"
        );
    }
    let mut ran = 0;
    for (line, message) in &commands {
        if NOT_RUN.iter().any(|(l, _)| l == line) {
            continue;
        }
        assert!(
            !line.contains(['\'', '"', '$', '|', '>', '<', ';', '&']),
            "'{line}': quoting and shell syntax are not interpreted by this test"
        );
        // The quick start builds and runs the CLI through cargo: the same command.
        let line = line
            .strip_prefix("cargo run --release -p lipvol-cli -- ")
            .map(|rest| format!("lipvol {rest}"))
            .unwrap_or_else(|| line.clone());
        let line = match SMALLER.iter().find(|(part, _, _)| line.contains(part)) {
            Some((_, size, _)) => format!("{line} {size}"),
            None => line,
        };
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(
            words[0], "lipvol",
            "'{line}' is not a lipvol command: run it here or list it in NOT_RUN"
        );
        let start = std::time::Instant::now();
        let o = Command::new(&lipvol)
            .current_dir(dir.path())
            .args(&words[1..])
            .output()
            .expect("run lipvol");
        eprintln!("{:7.2} s  {line}", start.elapsed().as_secs_f64());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "'{line}' failed: {err}");
        assert!(!err.contains("warning"), "'{line}' warned: {err}");
        for out in named_outputs(&words) {
            assert!(
                dir.path().join(&out).is_file(),
                "'{line}' did not write {out}"
            );
        }
        if let Some(msg) = message {
            assert!(
                err.contains(msg.as_str()),
                "'{line}' should print '{msg}': {err}"
            );
        }
        ran += 1;
    }
    assert!(ran >= 15, "only {ran} commands ran");
}

#[test]
fn the_readme_info_excerpt_is_what_info_prints() {
    let start = README
        .find("For the lobster:\n\n```text\n")
        .expect("the Choosing an iso-value excerpt")
        + "For the lobster:\n\n```text\n".len();
    let excerpt = &README[start..start + README[start..].find("```").expect("closed")];
    let o = Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(["info", &format!("{ROOT}/data/lobster.nrrd")])
        .output()
        .expect("info");
    assert!(o.status.success());
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(
        printed.contains(excerpt),
        "README's excerpt:\n{excerpt}\nis not in what info prints:\n{printed}"
    );
}

#[test]
fn comments_and_continuations_are_parsed_as_the_shell_does() {
    let text = "x\n```sh\nlipvol a 1:#40 \\\n   -o b.png   # note\n# only a comment\n\n```\n```python\nlipvol no\n```\n";
    assert_eq!(
        shell_lines(text),
        [("lipvol a 1:#40 -o b.png".to_string(), None)]
    );
    let said = "```sh\nlipvol x  # lipvol: done\n```\n";
    assert_eq!(
        shell_lines(said),
        [("lipvol x".to_string(), Some("lipvol: done".to_string()))]
    );
}
