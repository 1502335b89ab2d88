//! A reused byte buffer that JSON is written into by hand.
//!
//! serde_json would build the same text, but the state and scene messages of a large run are
//! gigabytes of JSON: writing numbers straight into one reused buffer (shortest round-trip
//! floats from `zmij`, integers from `itoa`) keeps the writer thread ahead of the simulation.

/// JSON text under construction.
#[derive(Default)]
pub(crate) struct JsonBuf {
    pub(crate) bytes: Vec<u8>,
    floats: zmij::Buffer,
    ints: itoa::Buffer,
}

impl JsonBuf {
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        Self {
            bytes: Vec::with_capacity(capacity),
            ..Self::default()
        }
    }

    pub(crate) fn clear(&mut self) {
        self.bytes.clear();
    }

    /// Text that is already valid JSON (punctuation, keys, constants).
    #[inline]
    pub(crate) fn raw(&mut self, text: &str) {
        self.bytes.extend_from_slice(text.as_bytes());
    }

    /// A number, or `null` when it is NaN or infinite (JSON has neither).
    #[inline]
    pub(crate) fn f64(&mut self, x: f64) {
        if x.is_finite() {
            self.bytes
                .extend_from_slice(self.floats.format_finite(x).as_bytes());
        } else {
            self.bytes.extend_from_slice(b"null");
        }
    }

    /// `x` rounded to `decimals` places, in fixed point (`12.345`); 0 when not finite, so a
    /// drawing never holds a null. Much cheaper than the shortest round-trip form.
    pub(crate) fn fixed(&mut self, x: f64, decimals: u32) {
        let scale = 10i64.pow(decimals);
        let scaled = (x * scale as f64).round();
        // Beyond ±9e15 the fixed form has no meaning left: write the plain number.
        if scaled.is_nan() || scaled.abs() >= 9e15 {
            self.f64(if x.is_finite() { x } else { 0.0 });
            return;
        }
        let scaled = scaled as i64;
        if scaled < 0 {
            self.bytes.push(b'-');
        }
        let magnitude = scaled.unsigned_abs();
        let (whole, frac) = (magnitude / scale as u64, magnitude % scale as u64);
        self.u64(whole);
        if decimals > 0 {
            self.bytes.push(b'.');
            let digits = self.ints.format(frac);
            for _ in digits.len()..decimals as usize {
                self.bytes.push(b'0');
            }
            self.bytes.extend_from_slice(digits.as_bytes());
        }
    }

    /// `Some(x)` as [`f64`](Self::f64), `None` as `null`.
    #[inline]
    pub(crate) fn opt_f64(&mut self, x: Option<f64>) {
        self.f64(x.unwrap_or(f64::NAN));
    }

    #[inline]
    pub(crate) fn u64(&mut self, n: u64) {
        self.bytes.extend_from_slice(self.ints.format(n).as_bytes());
    }

    pub(crate) fn bool(&mut self, b: bool) {
        self.raw(if b { "true" } else { "false" });
    }

    /// A JSON string literal, escaped.
    pub(crate) fn string(&mut self, text: &str) {
        self.bytes.push(b'"');
        for c in text.chars() {
            match c {
                '"' => self.raw("\\\""),
                '\\' => self.raw("\\\\"),
                '\n' => self.raw("\\n"),
                '\r' => self.raw("\\r"),
                '\t' => self.raw("\\t"),
                c if (c as u32) < 0x20 => {
                    self.raw("\\u00");
                    let hex = b"0123456789abcdef";
                    self.bytes.push(hex[(c as usize) >> 4]);
                    self.bytes.push(hex[(c as usize) & 0xf]);
                }
                c => {
                    let mut utf8 = [0u8; 4];
                    self.raw(c.encode_utf8(&mut utf8));
                }
            }
        }
        self.bytes.push(b'"');
    }

    /// Foxglove's `time`: `{"sec": s, "nsec": ns}` from nanoseconds.
    pub(crate) fn time(&mut self, ns: u64) {
        self.raw("{\"sec\":");
        self.u64(ns / 1_000_000_000);
        self.raw(",\"nsec\":");
        self.u64(ns % 1_000_000_000);
        self.raw("}");
    }
}

/// `log_time` of a sample at `t_s` (SPEC §5: round(t · 1e9) ns). Negative or non-finite times
/// give 0 rather than wrapping.
pub(crate) fn log_time_ns(t_s: f64) -> u64 {
    let ns = (t_s * 1e9).round();
    if ns > 0.0 {
        // `as` saturates at u64::MAX, far beyond any run.
        ns as u64
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(build: impl FnOnce(&mut JsonBuf)) -> String {
        let mut buf = JsonBuf::default();
        build(&mut buf);
        String::from_utf8(buf.bytes).unwrap()
    }

    #[test]
    fn numbers_read_back_exactly_and_undefined_is_null() {
        for x in [
            0.1 + 0.2,
            -27.513014786122742,
            1e-300,
            5e-324,
            1e300,
            -0.0,
            20.0,
        ] {
            let s = text(|b| b.f64(x));
            let back: f64 = serde_json::from_str(&s).unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{s}");
        }
        assert_eq!(text(|b| b.f64(f64::NAN)), "null");
        assert_eq!(text(|b| b.f64(f64::NEG_INFINITY)), "null");
        assert_eq!(text(|b| b.opt_f64(None)), "null");
        assert_eq!(text(|b| b.u64(u64::MAX)), "18446744073709551615");
    }

    #[test]
    fn fixed_point_rounds_and_reads_back() {
        assert_eq!(text(|b| b.fixed(12.3456, 3)), "12.346");
        assert_eq!(text(|b| b.fixed(-0.0004, 3)), "0.000");
        assert_eq!(text(|b| b.fixed(-0.0006, 3)), "-0.001");
        assert_eq!(text(|b| b.fixed(-29970.12, 3)), "-29970.120");
        assert_eq!(text(|b| b.fixed(0.1234565, 6)), "0.123457");
        assert_eq!(text(|b| b.fixed(7.0, 0)), "7");
        assert_eq!(text(|b| b.fixed(f64::NAN, 3)), "0.0");
        // Beyond the fixed form: the plain shortest number (`1e+300`).
        let huge: f64 = serde_json::from_str(&text(|b| b.fixed(1e300, 3))).unwrap();
        assert_eq!(huge, 1e300);
        for x in [-1234.5678, 0.0005, 987654.3210, -3.0] {
            let back: f64 = serde_json::from_str(&text(|b| b.fixed(x, 3))).unwrap();
            assert!((back - x).abs() <= 0.0005 + 1e-12, "{x} → {back}");
        }
    }

    #[test]
    fn strings_are_escaped() {
        let nasty = "a \"quoted\" \\ path\nwith\ttabs \u{1} and é";
        let s = text(|b| b.string(nasty));
        let back: String = serde_json::from_str(&s).unwrap();
        assert_eq!(back, nasty);
    }

    #[test]
    fn log_time_rounds_to_nanoseconds() {
        // 0.1 · 3 is 0.30000000000000004 s: still 300_000_000 ns after rounding.
        assert_eq!(log_time_ns(0.1 * 3.0), 300_000_000);
        assert_eq!(log_time_ns(299.9), 299_900_000_000);
        assert_eq!(log_time_ns(2.6e-9), 3);
        assert_eq!(log_time_ns(-1.0), 0);
        assert_eq!(log_time_ns(f64::NAN), 0);
        assert_eq!(
            text(|b| b.time(12_000_000_345)),
            "{\"sec\":12,\"nsec\":345}"
        );
    }
}
