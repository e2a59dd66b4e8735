//! The CLI's error: a message for the user and an exit code (2: bad input or usage,
//! 1: anything else).

use lipvol_io::IoError;

#[derive(Debug)]
pub struct CliError {
    pub code: i32,
    pub message: String,
}

impl CliError {
    /// Bad input or usage (exit code 2).
    pub fn input(message: impl Into<String>) -> CliError {
        CliError {
            code: 2,
            message: message.into(),
        }
    }

    /// A failure that is not the input's fault (exit code 1).
    pub fn failure(message: impl Into<String>) -> CliError {
        CliError {
            code: 1,
            message: message.into(),
        }
    }

    /// A library error about `what` (a file name or an option), always the input's fault
    /// except for an interrupted run.
    pub fn core(what: &str, e: lipvol::Error) -> CliError {
        let code = if matches!(e, lipvol::Error::Interrupted) {
            1
        } else {
            2
        };
        CliError {
            code,
            message: if what.is_empty() {
                e.to_string()
            } else {
                format!("{what}: {e}")
            },
        }
    }
}

impl From<IoError> for CliError {
    fn from(e: IoError) -> CliError {
        CliError {
            code: if e.is_input_error() { 2 } else { 1 },
            message: e.to_string(),
        }
    }
}
