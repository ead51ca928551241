//! The one error type of vislab: it names the input, where in it (a line, a field),
//! and what is wrong, so the CLI can print it as one line.

use std::fmt;

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// The input: a file path, a scene or path name, a command-line option.
    pub input: String,
    /// 1-based line in `input`, where the input is a text file.
    pub line: Option<usize>,
    pub message: String,
}

impl Error {
    pub fn new(input: impl Into<String>, message: impl Into<String>) -> Self {
        Error { input: input.into(), line: None, message: message.into() }
    }

    pub fn at_line(input: impl Into<String>, line: usize, message: impl Into<String>) -> Self {
        Error { input: input.into(), line: Some(line), message: message.into() }
    }

    /// An I/O failure on `path`.
    pub fn io(path: &std::path::Path, e: std::io::Error) -> Self {
        Error::new(path.display().to_string(), e.to_string())
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}: {}", self.input, l, self.message),
            None => write!(f, "{}: {}", self.input, self.message),
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;
