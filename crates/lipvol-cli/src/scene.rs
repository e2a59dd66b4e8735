//! `--scene FILE`: long options kept in a TOML or JSON file (by its extension).
//!
//! The file is turned into command-line tokens, inserted right after the subcommand's name
//! and so before the command line's own flags; clap then parses and validates everything
//! exactly as if it had been typed. Keys are the long options without their dashes
//! (`surface`, `clip-plane`, `ao`, ...); values are
//!
//! - `true` / `false` for a switch (`shadows = true`; `false` leaves it off),
//! - a string or a number for an option with a value (`ao = "8,4"`, `iso = 600`),
//! - a list of strings or numbers for a repeatable option (`surface = ["40:#e0c090"]`; a
//!   single value is a list of one).
//!
//! Precedence: an option given on the command line overrides the file's value of a
//! single-valued option or switch; the command line's values of a repeatable option are
//! added after the file's list.
//!
//! Everything wrong with the file (unreadable, not TOML/JSON, an unknown key, a value of the
//! wrong type) is refused here, before anything is read or written, naming the file and the
//! key; a value of the right type that the option's own parser refuses is refused by clap,
//! and `main` adds which file and key it came from.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use clap::{ArgAction, Args, Command};

use crate::error::CliError;

/// The `--scene` option itself, flattened into each subcommand that takes it (so that it
/// is in `--help` and clap accepts it); its value is read by [`expand`] before clap runs.
#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    /// A TOML or JSON file of long options by their names without dashes (`shadows =
    /// true`, `ao = "8,4"`, `surface = ["40:#e0c090", "120:red:0.4"]`), read before the
    /// command line: a flag given on the command line overrides the file's value, and adds
    /// to the file's list for a repeatable flag.
    #[arg(long, value_name = "FILE")]
    #[allow(dead_code)] // read from the raw arguments by scene::expand, before clap parses
    pub scene: Option<PathBuf>,
}

/// One value of a scene file, whichever syntax it came from.
enum Value {
    Bool(bool),
    /// A string, or a number in its decimal form: both become one option value.
    Scalar(String),
    List(Vec<Value>),
    /// A table, a date or a JSON null: never an option value.
    Other(&'static str),
}

impl Value {
    fn kind(&self) -> &'static str {
        match self {
            Value::Bool(_) => "a boolean",
            Value::Scalar(_) => "a string or number",
            Value::List(_) => "a list",
            Value::Other(k) => k,
        }
    }
}

/// The command line with the scene file's options spliced in.
pub struct Expanded {
    pub argv: Vec<OsString>,
    /// The scene file and the long names of the options it supplied (empty without one),
    /// so that a refusal by clap can say where a value came from.
    pub file: Option<PathBuf>,
    pub keys: Vec<String>,
}

/// Inserts the options of the `--scene FILE` given to the subcommand (if any) right after
/// the subcommand's name. `cmd` is the whole CLI's clap command.
pub fn expand(argv: Vec<OsString>, mut cmd: Command) -> Result<Expanded, CliError> {
    let unchanged = |argv| Expanded {
        argv,
        file: None,
        keys: Vec::new(),
    };
    cmd.build();
    let Some((at, sub)) = find_subcommand(&argv, &cmd) else {
        return Ok(unchanged(argv));
    };
    if !sub.get_arguments().any(|a| a.get_id() == "scene") {
        return Ok(unchanged(argv));
    }
    let rest: Vec<String> = argv[at + 1..]
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .take_while(|s| s != "--")
        .collect();
    let mut files = Vec::new();
    let mut i = 0;
    while i < rest.len() {
        if rest[i] == "--scene" {
            if let Some(f) = rest.get(i + 1) {
                files.push(f.clone());
            }
            i += 1;
        } else if let Some(f) = rest[i].strip_prefix("--scene=") {
            files.push(f.to_string());
        }
        i += 1;
    }
    let file = match files.as_slice() {
        [] => return Ok(unchanged(argv)),
        [f] => PathBuf::from(f),
        _ => return Err(CliError::input("--scene: give one scene file, not several")),
    };
    let entries = read(&file)?;
    let given = given_on_command_line(&rest, sub);
    let mut tokens = Vec::new();
    let mut bare = Vec::new();
    let mut keys = Vec::new();
    for (key, value) in entries {
        let arg = sub
            .get_arguments()
            .find(|a| a.get_long() == Some(key.as_str()))
            .filter(|_| key != "scene" && key != "help" && key != "version");
        let Some(arg) = arg else {
            let known: Vec<&str> = sub
                .get_arguments()
                .filter_map(|a| a.get_long())
                .filter(|l| !matches!(*l, "scene" | "help" | "version"))
                .collect();
            return Err(CliError::input(format!(
                "scene file '{}': unknown key '{key}': not an option of 'lipvol {}' (keys are \
                 its long options without the dashes: {})",
                file.display(),
                sub.get_name(),
                known.join(", ")
            )));
        };
        let flag = format!("--{key}");
        let wrong = |expected: &str, got: &Value| {
            CliError::input(format!(
                "scene file '{}': key '{key}': expected {expected} (as for {flag}), got {}",
                file.display(),
                got.kind()
            ))
        };
        let overridden = given.iter().any(|g| g == arg.get_id().as_str());
        let before = tokens.len();
        match arg.get_action() {
            ArgAction::SetTrue => match value {
                Value::Bool(true) if !overridden => tokens.push(flag.clone()),
                Value::Bool(_) => {}
                v => return Err(wrong("true or false", &v)),
            },
            ArgAction::Set => match value {
                Value::Scalar(s) if !overridden => tokens.push(format!("{flag}={s}")),
                Value::Scalar(_) => {}
                // An option whose value may be left out (`--caps [above|below]`): `true`
                // is the flag alone. It goes just before the `--scene` flag, so that what
                // follows it is a flag, never a word it would take as its value.
                Value::Bool(b) if optional_value(arg) => {
                    if b && !overridden {
                        bare.push(flag.clone());
                        keys.push(key.clone());
                    }
                }
                v if optional_value(arg) => {
                    return Err(wrong("true, false, a string or a number", &v));
                }
                v => return Err(wrong("a string or a number", &v)),
            },
            ArgAction::Append => {
                let items = match value {
                    Value::List(items) => items,
                    v @ Value::Scalar(_) => vec![v],
                    v => return Err(wrong("a list of strings or numbers", &v)),
                };
                for item in items {
                    match item {
                        Value::Scalar(s) => tokens.push(format!("{flag}={s}")),
                        v => {
                            return Err(wrong(
                                "a list of strings or numbers",
                                &Value::Other(match v {
                                    Value::Bool(_) => "a list holding a boolean",
                                    Value::List(_) => "a list holding a list",
                                    _ => "a list holding a table or null",
                                }),
                            ));
                        }
                    }
                }
            }
            _ => {
                return Err(CliError::input(format!(
                    "scene file '{}': key '{key}': {flag} cannot be set from a scene file",
                    file.display()
                )));
            }
        }
        if tokens.len() > before {
            keys.push(key);
        }
    }
    let scene_at = at
        + 1
        + rest
            .iter()
            .position(|t| t == "--scene" || t.starts_with("--scene="))
            .expect("found above");
    let mut out: Vec<OsString> = argv[..=at].to_vec();
    out.extend(tokens.into_iter().map(OsString::from));
    out.extend(argv[at + 1..scene_at].iter().cloned());
    out.extend(bare.into_iter().map(OsString::from));
    out.extend(argv[scene_at..].iter().cloned());
    Ok(Expanded {
        argv: out,
        file: Some(file),
        keys,
    })
}

/// Whether the option may be given without its value.
fn optional_value(arg: &clap::Arg) -> bool {
    arg.get_num_args().is_some_and(|n| n.min_values() == 0)
}

/// The index and clap command of the subcommand named on the command line: the first
/// token that is not a global option or its value.
fn find_subcommand<'a>(argv: &[OsString], cmd: &'a Command) -> Option<(usize, &'a Command)> {
    let mut i = 1;
    while i < argv.len() {
        let t = argv[i].to_string_lossy();
        if t == "--threads" {
            i += 2;
            continue;
        }
        if t.starts_with('-') {
            i += 1;
            continue;
        }
        return cmd.find_subcommand(t.as_ref()).map(|s| (i, s));
    }
    None
}

/// The ids of the subcommand's options that the command line gives, by their long names
/// (`--x`, `--x=v`, aliases included) or short ones (`-q`, `-qo`).
fn given_on_command_line(rest: &[String], sub: &Command) -> Vec<String> {
    let mut ids = Vec::new();
    for t in rest {
        if let Some(long) = t.strip_prefix("--") {
            let name = long.split('=').next().unwrap_or("");
            if let Some(a) = sub.get_arguments().find(|a| {
                a.get_long() == Some(name) || a.get_all_aliases().is_some_and(|v| v.contains(&name))
            }) {
                ids.push(a.get_id().to_string());
            }
        } else if let Some(shorts) = t.strip_prefix('-') {
            // Short switches may be grouped; the first short that takes a value ends the
            // group (the rest is its value). A negative number is no flag at all.
            for c in shorts.chars().take_while(char::is_ascii_alphabetic) {
                let Some(a) = sub.get_arguments().find(|a| a.get_short() == Some(c)) else {
                    break;
                };
                ids.push(a.get_id().to_string());
                if !matches!(a.get_action(), ArgAction::SetTrue) {
                    break;
                }
            }
        }
    }
    ids
}

/// The file's top-level keys and values, in the file's order.
fn read(file: &Path) -> Result<Vec<(String, Value)>, CliError> {
    let name = file.display();
    let ext = file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let is_toml = match ext.as_deref() {
        Some("toml") => true,
        Some("json") => false,
        _ => {
            return Err(CliError::input(format!(
                "scene file '{name}': unknown extension; expected .toml or .json"
            )));
        }
    };
    let text = std::fs::read_to_string(file)
        .map_err(|e| CliError::input(format!("scene file '{name}': cannot read it: {e}")))?;
    if is_toml {
        let doc: toml_edit::DocumentMut = text.parse().map_err(|e: toml_edit::TomlError| {
            CliError::input(format!(
                "scene file '{name}': not valid TOML: {}",
                e.to_string().trim_end()
            ))
        })?;
        Ok(doc
            .as_table()
            .iter()
            .map(|(k, item)| (k.to_string(), from_toml_item(item)))
            .collect())
    } else {
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| CliError::input(format!("scene file '{name}': not valid JSON: {e}")))?;
        let serde_json::Value::Object(map) = v else {
            return Err(CliError::input(format!(
                "scene file '{name}': expected a JSON object of options at the top level"
            )));
        };
        Ok(map.into_iter().map(|(k, v)| (k, from_json(v))).collect())
    }
}

fn from_toml_item(item: &toml_edit::Item) -> Value {
    match item {
        toml_edit::Item::Value(v) => from_toml(v),
        _ => Value::Other("a table"),
    }
}

fn from_toml(v: &toml_edit::Value) -> Value {
    use toml_edit::Value as T;
    match v {
        T::Boolean(b) => Value::Bool(*b.value()),
        T::String(s) => Value::Scalar(s.value().clone()),
        T::Integer(i) => Value::Scalar(i.value().to_string()),
        // Rust prints the shortest decimal that reads back as the same f64.
        T::Float(f) => Value::Scalar(f.value().to_string()),
        T::Array(a) => Value::List(a.iter().map(from_toml).collect()),
        T::InlineTable(_) => Value::Other("a table"),
        T::Datetime(_) => Value::Other("a date"),
    }
}

fn from_json(v: serde_json::Value) -> Value {
    use serde_json::Value as J;
    match v {
        J::Bool(b) => Value::Bool(b),
        J::String(s) => Value::Scalar(s),
        J::Number(n) => Value::Scalar(n.to_string()),
        J::Array(a) => Value::List(a.into_iter().map(from_json).collect()),
        J::Object(_) => Value::Other("an object"),
        J::Null => Value::Other("null"),
    }
}
