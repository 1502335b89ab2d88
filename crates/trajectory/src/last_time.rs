//! The last time of a trajectory CSV, read from its end.

use std::io::{self, Read, Seek, SeekFrom};

use csv::ByteRecord;

use crate::trajectory_reader::{clean_bytes, DEFAULT_DELIMITER};

/// The time of a comma-separated trajectory CSV's last non-blank line: see
/// [`last_time_s_delimited`].
pub fn last_time_s<R: Read + Seek>(input: &mut R, time_column: usize) -> io::Result<Option<f64>> {
    last_time_s_delimited(input, time_column, DEFAULT_DELIMITER)
}

/// The time of a trajectory CSV's last non-blank line, read from the end of the input without
/// parsing the rest (the file can be hundreds of megabytes): what a reader needs to know the
/// run's length before reading it. `time_column` is the index of `t`
/// ([`TrajectoryReader::time_column`]), `delimiter` the file's. `None` when that line has no
/// finite number there (the full read then reports why). The input is left at an unspecified
/// position.
pub fn last_time_s_delimited<R: Read + Seek>(
    input: &mut R,
    time_column: usize,
    delimiter: u8,
) -> io::Result<Option<f64>> {
    let len = input.seek(SeekFrom::End(0))?;
    let mut window = 4096u64;
    loop {
        let start = len.saturating_sub(window);
        input.seek(SeekFrom::Start(start))?;
        let mut bytes = Vec::new();
        input.by_ref().take(len - start).read_to_end(&mut bytes)?;
        let mut lines = bytes.split(|&b| b == b'\n');
        if start > 0 {
            // Probably cut: only lines wholly inside the chunk count.
            lines.next();
        }
        if let Some(last) = lines.rfind(|l| !l.trim_ascii().is_empty()) {
            return Ok(time_of_row(last, time_column, delimiter));
        }
        if start == 0 {
            return Ok(None);
        }
        window = window.saturating_mul(8);
    }
}

/// The time cell of one row, split and unquoted as [`TrajectoryReader`] does.
fn time_of_row(row: &[u8], time_column: usize, delimiter: u8) -> Option<f64> {
    let mut reader = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .has_headers(false)
        .flexible(true)
        .from_reader(row);
    let mut record = ByteRecord::new();
    if !reader.read_byte_record(&mut record).ok()? {
        return None;
    }
    let cell = clean_bytes(record.get(time_column)?);
    std::str::from_utf8(cell)
        .ok()?
        .parse::<f64>()
        .ok()
        .filter(|t| t.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn tail_time() {
        let text = "t,vehicle,x,v\n0,0,1,1\n0.5,0,2,1\n\n";
        let mut c = Cursor::new(text.as_bytes().to_vec());
        assert_eq!(last_time_s(&mut c, 0).unwrap(), Some(0.5));
        // Longer than the first chunk.
        let mut long = String::from("t,vehicle,x,v\n");
        for k in 0..2000 {
            long.push_str(&format!("{k},0,{k},1\n"));
        }
        let mut c = Cursor::new(long.into_bytes());
        assert_eq!(last_time_s(&mut c, 0).unwrap(), Some(1999.0));
        let mut c = Cursor::new(b"t,vehicle,x,v\n".to_vec());
        assert_eq!(last_time_s(&mut c, 0).unwrap(), None);
        // Blank lines at the end, another time column, a quoted cell.
        let mut c = Cursor::new(b"x,t\n1,0.5\n\n\n".to_vec());
        assert_eq!(last_time_s(&mut c, 1).unwrap(), Some(0.5));
        let mut c = Cursor::new(b"t,x\n\" 2.5 \",1\n".to_vec());
        assert_eq!(last_time_s(&mut c, 0).unwrap(), Some(2.5));
        // Another delimiter, quotes holding it, CRLF.
        let mut c = Cursor::new(b"x;note;t\r\n1;\"a;b\";0.5\r\n".to_vec());
        assert_eq!(last_time_s_delimited(&mut c, 2, b';').unwrap(), Some(0.5));
        assert_eq!(last_time_s(&mut c, 2).unwrap(), None);
        let mut c = Cursor::new(b"x\tt\n1\t7\n".to_vec());
        assert_eq!(last_time_s_delimited(&mut c, 1, b'\t').unwrap(), Some(7.0));
    }
}
