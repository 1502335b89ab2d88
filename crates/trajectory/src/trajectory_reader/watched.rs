//! The input as the CSV reader sees it, watched for its end.

use std::io::{self, Read};

/// The input as csv reads it, watched for its end. csv's positions count the `\n`s it has
/// read, and cannot tell a last row that ends with one from a row that ends the file without
/// one: knowing the input's length and last byte can.
pub(crate) struct Watched<R> {
    pub(crate) inner: R,
    pub(crate) bytes: u64,
    pub(crate) last: u8,
    pub(crate) ended: bool,
}

impl<R: Read> Read for Watched<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        match buf.get(..n).and_then(<[u8]>::last) {
            Some(&b) => {
                self.bytes += n as u64;
                self.last = b;
            }
            None => self.ended |= !buf.is_empty(),
        }
        Ok(n)
    }
}

impl<R> Watched<R> {
    /// Whether a record that csv ended at byte `end` ended with a `\n`.
    pub(crate) fn newline_before(&self, end: u64) -> bool {
        !(self.ended && end == self.bytes && self.last != b'\n')
    }
}
