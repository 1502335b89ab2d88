//! stopgo-metrics (being written).
