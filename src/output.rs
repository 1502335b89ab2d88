//! Output files that are whole or absent: written to a temporary file in the target's folder,
//! then renamed over it. An existing file is kept unless `--force`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use tempfile::NamedTempFile;

use crate::cli::CliError;

/// A file being written; [`PendingFile::commit`] puts it in place, dropping it removes it.
pub struct PendingFile {
    target: PathBuf,
    temp: NamedTempFile,
    force: bool,
}

impl PendingFile {
    /// Checks the target can be written (not an existing file without `force`, not a folder,
    /// its folder exists and is writable) and opens a temporary file beside it.
    pub fn create(target: &Path, force: bool) -> Result<Self, CliError> {
        let shown = target.display();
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
            .map_err(|e| {
                CliError::Failed(format!(
                    "{shown}: cannot create a file in {}: {e}",
                    dir.display()
                ))
            })?;
        Ok(PendingFile {
            target: target.to_path_buf(),
            temp,
            force,
        })
    }

    /// A buffered writer on the temporary file.
    pub fn writer(&self) -> Result<BufWriter<File>, CliError> {
        let f = self
            .temp
            .as_file()
            .try_clone()
            .map_err(|e| CliError::Failed(format!("{}: {e}", self.target.display())))?;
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
            .map_err(|e| CliError::Failed(format!("{}: {e}", self.target.display())))?;
        drop(w);
        self.commit()
    }

    /// Flushes to disk and renames into place.
    pub fn commit(self) -> Result<(), CliError> {
        let shown = self.target.display().to_string();
        // Temporary files are private (0600); a result file is an ordinary file.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = self
                .temp
                .as_file()
                .set_permissions(std::fs::Permissions::from_mode(0o644));
        }
        self.temp
            .as_file()
            .sync_all()
            .map_err(|e| CliError::Failed(format!("{shown}: {e}")))?;
        let result = if self.force {
            self.temp.persist(&self.target).map(|_| ())
        } else {
            self.temp.persist_noclobber(&self.target).map(|_| ())
        };
        result.map_err(|e| CliError::Failed(format!("{shown}: {}", e.error)))
    }
}
