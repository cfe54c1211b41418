//! The one error type of the crate: every error names the file, and the line when known.

use std::fmt;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file could not be read.
    #[error("{}: {source}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file was read but its content is wrong. `line` is 1-based.
    #[error("{}", Located { file, line: *line, message })]
    Parse { file: PathBuf, line: Option<usize>, message: String },
}

impl ImportError {
    /// An error at a 1-based line of `file`.
    pub fn at(file: &Path, line: usize, message: impl Into<String>) -> Self {
        Self::Parse { file: file.to_path_buf(), line: Some(line), message: message.into() }
    }

    /// An error about `file` as a whole.
    pub fn in_file(file: &Path, message: impl Into<String>) -> Self {
        Self::Parse { file: file.to_path_buf(), line: None, message: message.into() }
    }

    pub fn io(file: &Path, source: std::io::Error) -> Self {
        Self::Io { file: file.to_path_buf(), source }
    }

    pub fn file(&self) -> &Path {
        match self {
            Self::Io { file, .. } | Self::Parse { file, .. } => file,
        }
    }

    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Io { .. } => None,
            Self::Parse { line, .. } => *line,
        }
    }
}

/// `FILE:LINE: message`, or `FILE: message` without a line; also used for warnings.
pub(crate) struct Located<'a> {
    pub file: &'a Path,
    pub line: Option<usize>,
    pub message: &'a str,
}

impl fmt::Display for Located<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}: {}", self.file.display(), self.message),
            None => write!(f, "{}: {}", self.file.display(), self.message),
        }
    }
}

/// A warning line in the same `FILE:LINE: message` form as errors.
pub(crate) fn warning(file: &Path, line: Option<usize>, message: &str) -> String {
    Located { file, line, message }.to_string()
}

/// The largest input file read whole (the 350k-patch models of issue 14 are far below it).
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// Whether `file` is a regular file of at most [`MAX_FILE_BYTES`]: devices (`/dev/urandom`
/// never ends, `/dev/zero` fills memory), pipes and folders are refused by name.
pub fn check_regular(file: &Path) -> Result<(), ImportError> {
    let meta = std::fs::metadata(file).map_err(|e| ImportError::io(file, e))?;
    if !meta.is_file() {
        return Err(ImportError::in_file(file, "not a regular file (a device, pipe or folder): only files are read"));
    }
    if meta.len() > MAX_FILE_BYTES {
        let msg = format!("{} bytes, more than the {MAX_FILE_BYTES} a model or scene may have", meta.len());
        return Err(ImportError::in_file(file, msg));
    }
    Ok(())
}

/// Reads a whole regular file, naming it on failure.
pub fn read_file(file: &Path) -> Result<Vec<u8>, ImportError> {
    check_regular(file)?;
    std::fs::read(file).map_err(|e| ImportError::io(file, e))
}

/// Reads a whole text file, naming it on failure (and saying so when it is not UTF-8 text).
pub(crate) fn read_text(file: &Path) -> Result<String, ImportError> {
    String::from_utf8(read_file(file)?).map_err(|e| {
        ImportError::in_file(file, format!("not UTF-8 text (invalid byte at offset {})", e.utf8_error().valid_up_to()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_file_and_line() {
        let e = ImportError::at(Path::new("a/b.txt"), 7, "bad number `x`");
        assert_eq!(e.to_string(), "a/b.txt:7: bad number `x`");
        assert_eq!(e.line(), Some(7));
        let e = ImportError::in_file(Path::new("b.txt"), "no geometry");
        assert_eq!(e.to_string(), "b.txt: no geometry");
        let e = ImportError::io(Path::new("c.obj"), std::io::Error::from(std::io::ErrorKind::NotFound));
        assert!(e.to_string().starts_with("c.obj: "), "{e}");
        assert_eq!(e.file(), Path::new("c.obj"));
    }
}
