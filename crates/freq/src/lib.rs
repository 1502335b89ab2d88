//! stopgo-freq (being written).
