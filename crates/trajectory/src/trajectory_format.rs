//! Which reader a trajectory file needs: a CSV (docs/format.md §5) or SUMO's FCD XML.

use std::path::Path;

/// The format of a trajectory file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryFormat {
    /// Comma (or otherwise) separated values with a header.
    Csv,
    /// SUMO's floating car data, `<fcd-export>`.
    Fcd,
}

impl TrajectoryFormat {
    /// By the file's name when it says (`.xml`, so `.fcd.xml` too, means FCD; `.csv` and
    /// `.txt` mean CSV), else `None`.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "xml" => Some(Self::Fcd),
            "csv" | "txt" | "tsv" => Some(Self::Csv),
            _ => None,
        }
    }

    /// By the first bytes of the file: XML begins with `<` (after a BOM and white space; a
    /// CSV header cannot, its first column must be a name).
    pub fn from_content(head: &[u8]) -> Self {
        let head = head.strip_prefix(b"\xef\xbb\xbf").unwrap_or(head);
        match head.trim_ascii_start().first() {
            Some(b'<') => Self::Fcd,
            _ => Self::Csv,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_then_content_decide() {
        assert_eq!(
            TrajectoryFormat::from_path(Path::new("a/run.fcd.xml")),
            Some(TrajectoryFormat::Fcd)
        );
        assert_eq!(
            TrajectoryFormat::from_path(Path::new("run.CSV")),
            Some(TrajectoryFormat::Csv)
        );
        assert_eq!(TrajectoryFormat::from_path(Path::new("run.out")), None);
        assert_eq!(TrajectoryFormat::from_path(Path::new("run")), None);
        assert_eq!(
            TrajectoryFormat::from_content(b"\xef\xbb\xbf \n<?xml version=\"1.0\"?>"),
            TrajectoryFormat::Fcd
        );
        assert_eq!(
            TrajectoryFormat::from_content(b"t,vehicle,x,v\n"),
            TrajectoryFormat::Csv
        );
        assert_eq!(TrajectoryFormat::from_content(b""), TrajectoryFormat::Csv);
    }
}
