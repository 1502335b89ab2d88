//! The sweep's CSV on disk: written as `FILE.csv.partial`, renamed to `FILE.csv` when every
//! row is in, and read back by `--resume`.
//!
//! Whole output files are written to a temporary file and renamed (the house rule); a sweep
//! keeps the same rule with a temporary file of a known name, because an interrupted sweep's
//! rows must stay on disk to be resumed. Rows are written in run order and flushed as they
//! are done (see `execution`), so the partial file is always the header and the first rows of
//! the shard's runs, perhaps followed by an incomplete line (a kill during a write), which
//! resume drops.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::csv_row;
use super::error::SweepError;
use super::sweep_file::SweepFile;

/// What the output file needs to know of the runs that write it: its header and how each
/// run's row starts (a sweep's, or any other batch of indexed runs that writes one CSV row
/// per run, as `stopgo design` does).
pub trait RowLayout {
    /// The header line, with its newline.
    fn header(&self) -> String;
    /// The start of run `run`'s row that identifies it (resume checks it).
    fn row_prefix(&self, run: usize) -> String;
    /// Run `run` in words, for an error.
    fn describe(&self, run: usize) -> String;
}

impl RowLayout for SweepFile {
    fn header(&self) -> String {
        csv_row::header(self)
    }
    fn row_prefix(&self, run: usize) -> String {
        csv_row::row_prefix(self, run)
    }
    fn describe(&self, run: usize) -> String {
        SweepFile::describe(self, run)
    }
}

/// `FILE.csv.partial`, beside `FILE.csv`.
pub fn partial_path(target: &Path) -> PathBuf {
    let mut name = target.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// What a sweep will do with its output file, decided before any run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputPlan {
    /// Start a new partial file.
    Fresh,
    /// Continue the partial file: its first `rows` rows are done; `keep_bytes` is the length of
    /// its header and whole rows (0: the header is missing too).
    Resume { rows: usize, keep_bytes: u64 },
    /// `--resume` of a sweep whose file is already complete: nothing to do.
    Complete,
}

/// Rows of `runs` that `path` holds, checked against the sweep: the header must match and row
/// j must be run `runs[j]` with this sweep's axis values. Returns (rows, bytes of the header
/// and whole rows).
pub fn read_rows<L: RowLayout + ?Sized>(
    path: &Path,
    sweep: &L,
    runs: &[usize],
) -> Result<(usize, u64), SweepError> {
    let refuse = |message: String| SweepError::Output {
        path: path.to_path_buf(),
        message,
    };
    let file = File::open(path).map_err(|e| SweepError::io(path, e))?;
    let mut reader = BufReader::new(file);
    let header = sweep.header();
    let mut line = Vec::new();
    let mut kept = 0u64;
    let mut rows = 0usize;
    loop {
        line.clear();
        let n = reader
            .read_until(b'\n', &mut line)
            .map_err(|e| SweepError::io(path, e))?;
        if n == 0 || line.last() != Some(&b'\n') {
            // End of file, or a line cut by a kill: everything before it is kept.
            break;
        }
        let text = std::str::from_utf8(&line)
            .map_err(|_| refuse("is not a sweep CSV (not UTF-8 text)".into()))?;
        if kept == 0 {
            if text != header {
                return Err(refuse(format!(
                    "was written by another sweep: its header is `{}`, this sweep's is `{}`",
                    text.trim_end(),
                    header.trim_end()
                )));
            }
        } else {
            let Some(&run) = runs.get(rows) else {
                return Err(refuse(format!(
                    "has more rows than the {} runs of this sweep (or shard)",
                    runs.len()
                )));
            };
            if !text.starts_with(&sweep.row_prefix(run)) {
                return Err(refuse(format!(
                    "row {} should be run {run} with this sweep's values ({}), it starts `{}`: \
                     written by another sweep or shard",
                    rows + 1,
                    sweep.describe(run),
                    text.split(',').take(4).collect::<Vec<_>>().join(",")
                )));
            }
            rows += 1;
        }
        kept += n as u64;
    }
    Ok((rows, kept))
}

/// Decides what to do with `target` (see [`OutputPlan`]) without touching anything.
pub fn plan<L: RowLayout + ?Sized>(
    target: &Path,
    sweep: &L,
    runs: &[usize],
    resume: bool,
    force: bool,
) -> Result<OutputPlan, SweepError> {
    let refuse = |path: &Path, message: &str| SweepError::Output {
        path: path.to_path_buf(),
        message: message.into(),
    };
    if target.is_dir() {
        return Err(refuse(target, "is a directory, not a file"));
    }
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(refuse(
            target,
            &format!("folder {} does not exist", dir.display()),
        ));
    }
    let partial = partial_path(target);
    if resume {
        if partial.exists() {
            let (rows, keep_bytes) = read_rows(&partial, sweep, runs)?;
            return Ok(OutputPlan::Resume { rows, keep_bytes });
        }
        if target.exists() {
            let (rows, _) = read_rows(target, sweep, runs)?;
            if rows == runs.len() {
                return Ok(OutputPlan::Complete);
            }
            return Err(refuse(
                target,
                &format!(
                    "holds {rows} of the {} rows and no partial file is beside it: \
                     it was not written by this sweep (or shard); --force starts again",
                    runs.len()
                ),
            ));
        }
        return Ok(OutputPlan::Fresh);
    }
    if !force {
        if target.exists() {
            return Err(refuse(
                target,
                "already exists (--force replaces it, --resume continues the sweep that wrote it)",
            ));
        }
        if partial.exists() {
            return Err(refuse(
                &partial,
                "holds the rows of an interrupted sweep: --resume continues it, --force starts again",
            ));
        }
    }
    Ok(OutputPlan::Fresh)
}

/// The partial file being written.
pub struct OutputFile {
    target: PathBuf,
    partial: PathBuf,
    writer: BufWriter<File>,
}

impl OutputFile {
    /// Opens the partial file as `plan` says (never for [`OutputPlan::Complete`]): a new file
    /// with the header, or the old one cut after its last whole row.
    pub fn open<L: RowLayout + ?Sized>(
        target: &Path,
        sweep: &L,
        plan: &OutputPlan,
    ) -> Result<Self, SweepError> {
        let partial = partial_path(target);
        let io = |e| SweepError::io(&partial, e);
        let keep = match plan {
            OutputPlan::Resume { keep_bytes, .. } => *keep_bytes,
            _ => 0,
        };
        let mut file = if keep == 0 {
            File::create(&partial).map_err(io)?
        } else {
            let mut f = OpenOptions::new().write(true).open(&partial).map_err(io)?;
            f.set_len(keep).map_err(io)?;
            f.seek(SeekFrom::End(0)).map_err(io)?;
            f
        };
        if keep == 0 {
            file.write_all(sweep.header().as_bytes())
                .and_then(|_| file.flush())
                .map_err(io)?;
        }
        Ok(OutputFile {
            target: target.to_path_buf(),
            partial: partial.clone(),
            writer: BufWriter::with_capacity(1 << 16, file),
        })
    }

    /// Where rows go.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        &mut self.writer
    }

    /// The partial file's path.
    pub fn partial(&self) -> &Path {
        &self.partial
    }

    /// Every row is in: flushes to disk and renames the partial file to the target.
    pub fn complete(self) -> Result<(), SweepError> {
        let partial = self.partial;
        let file = self
            .writer
            .into_inner()
            .map_err(|e| SweepError::io(&partial, e.into_error()))?;
        file.sync_all().map_err(|e| SweepError::io(&partial, e))?;
        std::fs::rename(&partial, &self.target).map_err(|e| SweepError::io(&self.target, e))
    }
}
