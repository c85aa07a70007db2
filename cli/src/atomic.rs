//! Atomic output files: every file a command writes goes through here.
//!
//! The content is written to a temporary file in the target's directory
//! (same file system, so the final `rename` is atomic on POSIX), flushed and
//! synced, then renamed over the target. A write that fails midway (a full
//! disk, a killed process) leaves the previous file untouched and removes
//! the temporary one. Missing parent directories are created, for every
//! command alike. An output path that names one of the command's inputs is
//! refused before anything is computed.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use anyhow::anyhow;

use crate::output::{bad_input, failed, CliError};

/// Distinguishes temporary files of one process writing several outputs.
static COUNTER: AtomicU32 = AtomicU32::new(0);

/// Creates the parent directory of `path` when it is missing.
pub fn create_parent(path: &Path) -> Result<(), CliError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => fs::create_dir_all(dir).map_err(|e| {
            failed(anyhow!(
                "{}: cannot create the directory: {e}",
                dir.display()
            ))
        }),
        _ => Ok(()),
    }
}

/// A temporary path beside `target` that keeps its extension (the PNG
/// writer picks the format by it): `dir/.name.empc-tmp-PID-K.ext`.
fn temp_path(target: &Path) -> PathBuf {
    let name = target
        .file_stem()
        .map_or_else(|| "out".into(), |s| s.to_string_lossy().into_owned());
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut file = format!(".{name}.empc-tmp-{}-{k}", std::process::id());
    if let Some(ext) = target.extension() {
        file.push('.');
        file.push_str(&ext.to_string_lossy());
    }
    target.with_file_name(file)
}

/// Runs `write` on a temporary path beside `path`, then renames the result
/// over `path`. On any error the temporary file is removed and `path` is
/// left as it was. `write` may be a library writer that takes a path.
pub fn write_via_path<E>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), CliError>
where
    E: Into<anyhow::Error>,
{
    create_parent(path)?;
    let tmp = temp_path(path);
    let result = write(&tmp)
        .map_err(|e| {
            let e: anyhow::Error = e.into();
            anyhow!("{}: {e}", path.display())
        })
        .and_then(|()| {
            // The writer may have closed the file without syncing it.
            File::open(&tmp)
                .and_then(|f| f.sync_all())
                .map_err(|e| anyhow!("{}: {e}", path.display()))
        })
        .and_then(|()| {
            fs::rename(&tmp, path)
                .map_err(|e| anyhow!("{}: cannot replace the file: {e}", path.display()))
        });
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(failed)
}

/// Writes what `fill` produces into `path`, atomically.
pub fn write_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), CliError> {
    write_via_path(path, |tmp| -> io::Result<()> {
        let mut out = BufWriter::new(File::create(tmp)?);
        fill(&mut out)?;
        out.flush()?;
        out.into_inner().map_err(|e| e.into_error())?.sync_all()
    })
}

/// Writes bytes (a text, a picture) into `path`, atomically.
pub fn write_bytes(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), CliError> {
    write_with(path, |out| out.write_all(bytes.as_ref()))
}

/// Refuses an output path that names an input (exit 2): `empc regions X.json
/// -o X.json` would otherwise replace the problem by its partition.
pub fn refuse_overwriting_inputs<'a>(
    flag: &str,
    output: &Path,
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Result<(), CliError> {
    let out = canonical_or_self(output);
    for input in inputs {
        if canonical_or_self(input) == out {
            return Err(bad_input(anyhow!(
                "{flag} {}: is also an input of this command; write the output elsewhere",
                output.display()
            )));
        }
    }
    Ok(())
}

/// The canonical path when the file exists (links and `./` resolved), the
/// path itself otherwise (an absent output cannot be an input).
fn canonical_or_self(path: &Path) -> PathBuf {
    fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that accepts `left` bytes, then fails like a full disk.
    struct FailsMidway<'a> {
        inner: &'a mut dyn Write,
        left: usize,
    }

    impl Write for FailsMidway<'_> {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if self.left == 0 {
                return Err(io::Error::other("no space left on device (simulated)"));
            }
            let n = buf.len().min(self.left);
            self.left -= n;
            self.inner.write(&buf[..n])
        }
        fn flush(&mut self) -> io::Result<()> {
            self.inner.flush()
        }
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("empc-atomic-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        dir
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains("empc-tmp"))
            .collect()
    }

    #[test]
    fn a_write_failing_midway_keeps_the_old_file() {
        let dir = scratch("midway");
        let path = dir.join("partition.json");
        write_bytes(&path, "old, valid content").unwrap();
        let big = vec![b'x'; 1 << 20];
        let result = write_with(&path, |out| {
            let mut failing = FailsMidway {
                inner: out,
                left: 4096,
            };
            failing.write_all(&big)
        });
        assert!(matches!(result, Err(CliError::Failed(_))));
        assert_eq!(fs::read_to_string(&path).unwrap(), "old, valid content");
        assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn parents_are_created_and_the_new_content_replaces_the_old() {
        let dir = scratch("parents");
        let path = dir.join("a/b/fig.svg");
        write_bytes(&path, "one").unwrap();
        write_bytes(&path, "two").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "two");
        assert!(leftovers(path.parent().unwrap()).is_empty());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_path_writer_error_keeps_the_old_file_and_keeps_the_extension() {
        let dir = scratch("path");
        let path = dir.join("fig.png");
        write_bytes(&path, "old").unwrap();
        let result = write_via_path(&path, |tmp| -> io::Result<()> {
            assert_eq!(tmp.extension().unwrap(), "png");
            fs::write(tmp, "half")?;
            Err(io::Error::other("encoder failed"))
        });
        assert!(result.is_err());
        assert_eq!(fs::read_to_string(&path).unwrap(), "old");
        assert!(leftovers(&dir).is_empty());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_output_equal_to_an_input_is_refused() {
        let dir = scratch("same");
        let path = dir.join("p.json");
        write_bytes(&path, "{}").unwrap();
        let again = dir.join(".").join("p.json");
        let err = refuse_overwriting_inputs("-o", &again, [path.as_path()]).unwrap_err();
        assert!(matches!(err, CliError::BadInput(_)));
        let other = dir.join("q.json");
        refuse_overwriting_inputs("-o", &other, [path.as_path()]).unwrap();
        fs::remove_dir_all(&dir).unwrap();
    }
}
