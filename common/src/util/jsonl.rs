//! JSON-lines logs that survive being cut off: records are appended one line at a time and
//! synced, so a crash or a flat battery can only tear the last line. Reading drops a last line
//! that lacks its newline and truncates the file to the whole lines before anything is
//! appended again, so a log never holds a half record followed by a whole one.

use serde::{de::DeserializeOwned, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Why a log cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum JsonlError {
    /// The file could not be read, or its torn tail not cut off.
    #[error("cannot {doing} {path}: {source}")]
    Io {
        /// What was being done.
        doing: &'static str,
        /// The log.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// A whole line is not a record.
    #[error("line {line} of {path} is not {kind}: {message}")]
    Record {
        /// The line, from 1.
        line: usize,
        /// The log.
        path: PathBuf,
        /// What the line should have been ("a case record").
        kind: &'static str,
        /// What the parser said.
        message: String,
    },
}

/// The records of a log, read by [`read_repairing`].
#[derive(Debug)]
pub struct Read<T> {
    /// Every whole line's record, in order.
    pub records: Vec<T>,
    /// Whether a torn last line was dropped (and cut off the file).
    pub dropped_torn_line: bool,
}

/// Reads every record of the log at `path` (each line one `kind`), dropping a torn last line
/// and cutting it off the file.
pub fn read_repairing<T: DeserializeOwned>(
    path: &Path,
    kind: &'static str,
) -> Result<Read<T>, JsonlError> {
    let io_error = |doing, source| JsonlError::Io {
        doing,
        path: path.to_path_buf(),
        source,
    };
    let text = std::fs::read_to_string(path).map_err(|e| io_error("read", e))?;
    let whole = text.rfind('\n').map_or(0, |i| i + 1);
    let dropped_torn_line = whole < text.len();
    if dropped_torn_line {
        super::files::write_atomic(path, &text.as_bytes()[..whole])
            .map_err(|e| io_error("cut the torn last line off", e))?;
    }
    let records = text[..whole]
        .lines()
        .enumerate()
        .map(|(n, line)| {
            serde_json::from_str(line).map_err(|e| JsonlError::Record {
                line: n + 1,
                path: path.to_path_buf(),
                kind,
                message: e.to_string(),
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(Read {
        records,
        dropped_torn_line,
    })
}

/// A log open for appending, one synced line per record.
#[derive(Debug)]
pub struct Appender {
    file: File,
    path: PathBuf,
}

impl Appender {
    /// Creates a new log; an existing file is never overwritten.
    pub fn create_new(path: &Path) -> io::Result<Appender> {
        let file = OpenOptions::new().write(true).create_new(true).open(path)?;
        Ok(Appender {
            file,
            path: path.to_path_buf(),
        })
    }

    /// Opens a log for appending, creating it if it does not exist (read it with
    /// [`read_repairing`] first, so that no torn line stays in front of the new ones).
    pub fn open(path: &Path) -> io::Result<Appender> {
        let file = OpenOptions::new().append(true).create(true).open(path)?;
        Ok(Appender {
            file,
            path: path.to_path_buf(),
        })
    }

    /// Appends one record as a line and syncs it to disk.
    pub fn append<T: Serialize>(&mut self, record: &T) -> io::Result<()> {
        let mut line = serde_json::to_string(record)?;
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.sync_data())
            .map_err(|e| {
                io::Error::new(
                    e.kind(),
                    format!("cannot write {}: {e}", self.path.display()),
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("gaitmap-jsonl-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn a_torn_last_line_is_dropped_and_cut_off_before_appending() {
        let path = scratch("torn.jsonl");
        std::fs::write(&path, "[1]\n[2]\n[3, 4").unwrap();
        let read: Read<Vec<u32>> = read_repairing(&path, "a list").unwrap();
        assert_eq!(read.records, vec![vec![1], vec![2]]);
        assert!(read.dropped_torn_line);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "[1]\n[2]\n");
        Appender::open(&path).unwrap().append(&vec![5u32]).unwrap();
        let read: Read<Vec<u32>> = read_repairing(&path, "a list").unwrap();
        assert_eq!(read.records, vec![vec![1], vec![2], vec![5]]);
        assert!(!read.dropped_torn_line);
    }

    #[test]
    fn a_whole_line_that_is_no_record_is_named_and_the_file_left_alone() {
        let path = scratch("bad.jsonl");
        std::fs::write(&path, "[1]\nnot json\n[2]\n").unwrap();
        let err = read_repairing::<Vec<u32>>(&path, "a list").unwrap_err();
        assert!(
            err.to_string().starts_with("line 2 of ") && err.to_string().contains("is not a list"),
            "{err}"
        );
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "[1]\nnot json\n[2]\n"
        );
    }

    #[test]
    fn a_new_log_never_overwrites_an_old_one() {
        let path = scratch("kept.jsonl");
        std::fs::write(&path, "[1]\n").unwrap();
        assert!(Appender::create_new(&path).is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "[1]\n");
    }
}
