//! A small protobuf writer for the messages formatted on every frame.
//!
//! The state, metrics and scene cubes are written field by field into a reused buffer rather
//! than built as message structs and encoded: a 1000-vehicle frame is then a few passes over
//! flat arrays, with no allocation. Fields are written in field-number order, every one that
//! is present even when it equals its default (a decoder reads an explicit 0 as 0), so that a
//! message's length is known before its bytes are written. Foxglove's own message types
//! (`foxglove` crate) are used wherever a message is built once or rarely; the tests decode
//! every message with the schemas stored in the file.

/// Wire types.
const VARINT: u8 = 0;
const FIXED64: u8 = 1;
const LEN: u8 = 2;

/// Bytes of a varint.
pub(crate) fn varint_len(mut n: u64) -> usize {
    let mut len = 1;
    while n >= 0x80 {
        n >>= 7;
        len += 1;
    }
    len
}

/// Bytes of a double field (tag below 16, as every field written here).
pub(crate) const DOUBLE_FIELD_LEN: usize = 9;

/// Bytes of a varint field of value `n` (tag below 16).
pub(crate) fn varint_field_len(n: u64) -> usize {
    1 + varint_len(n)
}

/// Bytes of a length-delimited field holding `len` bytes (tag below 16).
pub(crate) fn len_field_len(len: usize) -> usize {
    1 + varint_len(len as u64) + len
}

/// A message being written.
#[derive(Debug, Clone, Default)]
pub(crate) struct ProtoBuf {
    pub(crate) bytes: Vec<u8>,
}

impl ProtoBuf {
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        Self {
            bytes: Vec::with_capacity(capacity),
        }
    }

    pub(crate) fn clear(&mut self) {
        self.bytes.clear();
    }

    fn key(&mut self, field: u32, wire: u8) {
        self.varint_raw(u64::from(field) << 3 | u64::from(wire));
    }

    fn varint_raw(&mut self, mut n: u64) {
        while n >= 0x80 {
            self.bytes.push((n as u8) | 0x80);
            n >>= 7;
        }
        self.bytes.push(n as u8);
    }

    pub(crate) fn double(&mut self, field: u32, x: f64) {
        self.key(field, FIXED64);
        self.bytes.extend_from_slice(&x.to_le_bytes());
    }

    /// An optional double: absent when `x` is NaN (undefined, e.g. the leader's gap).
    pub(crate) fn opt_double(&mut self, field: u32, x: f64) {
        if !x.is_nan() {
            self.double(field, x);
        }
    }

    pub(crate) fn varint(&mut self, field: u32, n: u64) {
        self.key(field, VARINT);
        self.varint_raw(n);
    }

    /// The key and length of a length-delimited field whose `len` bytes follow.
    pub(crate) fn len_prefix(&mut self, field: u32, len: usize) {
        self.key(field, LEN);
        self.varint_raw(len as u64);
    }

    /// A length-delimited field: an already encoded message, or a string.
    pub(crate) fn len_field(&mut self, field: u32, bytes: &[u8]) {
        self.len_prefix(field, bytes.len());
        self.bytes.extend_from_slice(bytes);
    }

    pub(crate) fn raw(&mut self, bytes: &[u8]) {
        self.bytes.extend_from_slice(bytes);
    }
}

/// `log_time` of a sample at `t_s` (docs/format.md §5: round(t · 1e9) ns). Negative or non-finite
/// times give 0 rather than wrapping.
pub(crate) fn log_time_ns(t_s: f64) -> u64 {
    let ns = (t_s * 1e9).round();
    if ns > 0.0 {
        // `as` saturates at u64::MAX, far beyond any run.
        ns as u64
    } else {
        0
    }
}

/// Foxglove's timestamp of a log time; saturates past the year 2106 of `u32` seconds.
pub(crate) fn timestamp(ns: u64) -> foxglove::messages::Timestamp {
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    foxglove::messages::Timestamp::new(sec, (ns % 1_000_000_000) as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_are_what_is_written() {
        for n in [
            0,
            1,
            127,
            128,
            16_383,
            16_384,
            u64::from(u32::MAX),
            u64::MAX,
        ] {
            let mut b = ProtoBuf::default();
            b.varint(3, n);
            assert_eq!(b.bytes.len(), varint_field_len(n), "{n}");
        }
        let mut b = ProtoBuf::default();
        b.double(15, 1.5);
        assert_eq!(b.bytes.len(), DOUBLE_FIELD_LEN);
        assert_eq!(b.bytes[0], 15 << 3 | 1);
        let mut b = ProtoBuf::default();
        b.len_field(2, &[7; 200]);
        assert_eq!(b.bytes.len(), len_field_len(200));
        assert_eq!(&b.bytes[..3], &[2 << 3 | 2, 200, 1]);
        let mut b = ProtoBuf::default();
        b.opt_double(1, f64::NAN);
        assert!(b.bytes.is_empty());
    }

    #[test]
    fn log_times_round_and_saturate() {
        assert_eq!(log_time_ns(0.1), 100_000_000);
        assert_eq!(log_time_ns(-1.0), 0);
        assert_eq!(log_time_ns(f64::NAN), 0);
        let t = timestamp(3_000_000_007);
        assert_eq!((t.sec(), t.nsec()), (3, 7));
    }
}
