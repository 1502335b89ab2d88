//! stopgo-dde (being written).
