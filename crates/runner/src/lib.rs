//! stopgo-runner (being written).
