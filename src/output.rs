//! Output files that are whole or absent: written to a temporary file in the target's folder,
//! then renamed over it. An existing file is kept unless `--force`.
//!
//! A target that exists and is a character device or a pipe (`/dev/stdout`, `/dev/null`, a
//! FIFO) is written in place: it holds no file that could be partial, and renaming a temporary
//! file over it would replace the device itself (`/dev/full` is ENOSPC then, as it should be).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use tempfile::NamedTempFile;

use crate::cli::error::{CliError, Context};

/// A file being written; [`PendingFile::commit`] puts it in place, dropping it removes it.
pub struct PendingFile {
    target: PathBuf,
    sink: Sink,
    force: bool,
}

/// Where the bytes go until the commit.
enum Sink {
    /// A temporary file beside the target, renamed over it at the commit.
    Temp(NamedTempFile),
    /// A device or pipe, written directly.
    Direct(File),
}

/// Opens an existing character device or FIFO for writing; `None` for anything else.
#[cfg(unix)]
fn open_special(target: &Path) -> Result<Option<File>, CliError> {
    use std::os::unix::fs::FileTypeExt;
    let shown = target.display();
    let Ok(meta) = std::fs::metadata(target) else {
        return Ok(None);
    };
    let kind = meta.file_type();
    if kind.is_block_device() {
        return Err(CliError::BadInput(format!(
            "{shown}: is a block device, not a file (stopgo will not write over a disk)"
        )));
    }
    if kind.is_char_device() || kind.is_fifo() {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(target)
            .failed_in(format_args!("{shown}: cannot open for writing"))?;
        return Ok(Some(file));
    }
    Ok(None)
}

#[cfg(not(unix))]
fn open_special(_target: &Path) -> Result<Option<File>, CliError> {
    Ok(None)
}

impl PendingFile {
    /// Checks the target can be written (not an existing file without `force`, not a folder,
    /// its folder exists and is writable) and opens a temporary file beside it; an existing
    /// character device or FIFO is opened as it is, a block device refused.
    pub fn create(target: &Path, force: bool) -> Result<Self, CliError> {
        let shown = target.display();
        if let Some(file) = open_special(target)? {
            return Ok(PendingFile {
                target: target.to_path_buf(),
                sink: Sink::Direct(file),
                force,
            });
        }
        if target.is_dir() {
            return Err(CliError::BadInput(format!(
                "{shown}: is a directory, not a file"
            )));
        }
        if target.exists() && !force {
            return Err(CliError::BadInput(format!(
                "{shown}: already exists (use --force to replace it)"
            )));
        }
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            return Err(CliError::BadInput(format!(
                "{shown}: folder {} does not exist",
                dir.display()
            )));
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let temp = tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(".part")
            .tempfile_in(&dir)
            .failed_in(format_args!(
                "{shown}: cannot create a file in {}",
                dir.display()
            ))?;
        Ok(PendingFile {
            target: target.to_path_buf(),
            sink: Sink::Temp(temp),
            force,
        })
    }

    /// A buffered writer on the temporary file.
    pub fn writer(&self) -> Result<BufWriter<File>, CliError> {
        let file = match &self.sink {
            Sink::Temp(temp) => temp.as_file(),
            Sink::Direct(file) => file,
        };
        let f = file.try_clone().failed_in(self.target.display())?;
        Ok(BufWriter::with_capacity(1 << 20, f))
    }

    /// The target path (for messages).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Writes `bytes` as the whole content and puts the file in place.
    pub fn write_and_commit(self, bytes: &[u8]) -> Result<(), CliError> {
        let mut w = self.writer()?;
        w.write_all(bytes)
            .and_then(|_| w.flush())
            .failed_in(self.target.display())?;
        drop(w);
        self.commit()
    }

    /// Flushes to disk and renames into place.
    pub fn commit(self) -> Result<(), CliError> {
        let shown = self.target.display().to_string();
        let temp = match self.sink {
            Sink::Temp(temp) => temp,
            // The writers have flushed into the device: nothing to put in place.
            Sink::Direct(_) => return Ok(()),
        };
        // Temporary files are private (0600); a result file is an ordinary file.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = temp
                .as_file()
                .set_permissions(std::fs::Permissions::from_mode(0o644));
        }
        temp.as_file().sync_all().failed_in(&shown)?;
        let result = if self.force {
            temp.persist(&self.target).map(|_| ())
        } else {
            temp.persist_noclobber(&self.target).map(|_| ())
        };
        result.map_err(|e| e.error).failed_in(&shown)
    }
}
