//! The one way sortie opens a file it reads (scenarios, experiments, replays, results files,
//! an output folder's `experiment.ron`): only a regular file (after following links), and never
//! more than a documented limit, whatever length the file reports.
//!
//! The kind is checked with `metadata` *before* opening: opening a FIFO for reading blocks
//! until a writer comes, and `/dev/zero` reports a length of 0 but never ends. Reading goes
//! through `take(limit + 1)`, so a file that grows, or lies about its size, stops at the limit.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Why a file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error("{path}: cannot read {what}: {source}")]
    Io {
        path: PathBuf,
        what: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {kind}, not a regular file: refusing to read it as {what}")]
    NotRegular { path: PathBuf, what: &'static str, kind: &'static str },
    #[error("{path}: {}more than the {limit}-byte limit for {what}", bytes.map_or_else(String::new, |b| format!("{b} bytes, ")))]
    TooLarge { path: PathBuf, what: &'static str, bytes: Option<u64>, limit: u64 },
}

impl InputError {
    /// The file does not exist (a dangling link counts as missing).
    pub fn is_not_found(&self) -> bool {
        matches!(self, InputError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound)
    }
}

impl From<InputError> for std::io::Error {
    fn from(e: InputError) -> Self {
        let kind = match &e {
            InputError::Io { source, .. } => source.kind(),
            InputError::NotRegular { .. } | InputError::TooLarge { .. } => std::io::ErrorKind::InvalidInput,
        };
        std::io::Error::new(kind, e.to_string())
    }
}

/// What a path is, when it is not a regular file.
fn kind_of(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "is a FIFO";
        }
        if t.is_char_device() {
            return "is a character device";
        }
        if t.is_block_device() {
            return "is a block device";
        }
        if t.is_socket() {
            return "is a socket";
        }
    }
    if t.is_dir() { "is a directory" } else { "is not a regular file" }
}

/// Opens `path` for reading if it is a regular file (links followed) whose reported length
/// is at most `limit`; `what` names the input in errors ("a scenario", "a replay", …).
/// The returned reader yields at most `limit + 1` bytes: a reader that gets more than `limit`
/// must refuse the file ([`read_bounded`] does).
pub fn open_bounded(path: &Path, limit: u64, what: &'static str) -> Result<std::io::Take<File>, InputError> {
    let io = |source| InputError::Io { path: path.to_owned(), what, source };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.file_type().is_file() {
        return Err(InputError::NotRegular { path: path.to_owned(), what, kind: kind_of(meta.file_type()) });
    }
    if meta.len() > limit {
        return Err(InputError::TooLarge { path: path.to_owned(), what, bytes: Some(meta.len()), limit });
    }
    Ok(File::open(path).map_err(io)?.take(limit.saturating_add(1)))
}

/// Reads a whole regular file of at most `limit` bytes (see [`open_bounded`]).
pub fn read_bounded(path: &Path, limit: u64, what: &'static str) -> Result<Vec<u8>, InputError> {
    let mut reader = open_bounded(path, limit, what)?;
    let mut bytes = Vec::new();
    reader.read_to_end(&mut bytes).map_err(|source| InputError::Io { path: path.to_owned(), what, source })?;
    if bytes.len() as u64 > limit {
        return Err(InputError::TooLarge { path: path.to_owned(), what, bytes: None, limit });
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_what_is_not_a_regular_file_and_stops_at_the_limit() {
        let dir = std::env::temp_dir().join(format!("sortie-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = read_bounded(&dir, 10, "a scenario").unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        #[cfg(unix)]
        {
            let e = read_bounded(Path::new("/dev/zero"), 10, "a scenario").unwrap_err();
            assert!(e.to_string().contains("is a character device"), "{e}");
        }
        let f = dir.join("f");
        std::fs::write(&f, b"0123456789").unwrap();
        assert_eq!(read_bounded(&f, 10, "a scenario").unwrap().len(), 10);
        let e = read_bounded(&f, 9, "a scenario").unwrap_err();
        assert!(e.to_string().contains("10 bytes, more than the 9-byte limit"), "{e}");
        assert!(read_bounded(&dir.join("missing"), 9, "a scenario").unwrap_err().is_not_found());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
