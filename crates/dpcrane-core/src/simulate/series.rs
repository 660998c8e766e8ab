//! What a simulation run returns: the recorded series (rows of [`SERIES_COLUMNS`]) and
//! the metrics, as a [`Simulation`], and where a streaming run's rows go ([`RowSink`],
//! [`STREAM_ROWS`] at a time).

use super::{Controller, Metrics};

/// Column names of a simulation's series (CSV header, Python dict keys).
pub const SERIES_COLUMNS: [&str; 24] = [
    "t",
    "x",
    "xdot",
    "xddot",
    "l1",
    "l1dot",
    "theta1_deg",
    "theta1dot_deg",
    "theta2_deg",
    "theta2dot_deg",
    "fx",
    "fl",
    "x2",
    "y2",
    "x_r",
    "xdot_r",
    "l1_r",
    "l1dot_r",
    "theta1_r_deg",
    "theta2_r_deg",
    "x2_r",
    "y2_r",
    "fx_ff",
    "fl_ff",
];

/// A simulation run: recorded series (rows of [`SERIES_COLUMNS`]) and metrics.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// Row-major recorded samples, `SERIES_COLUMNS.len()` values per row.
    pub rows: Vec<[f64; 24]>,
    /// Summary metrics.
    pub metrics: Metrics,
    /// Controller used.
    pub controller: Controller,
    /// Step used, s.
    pub dt: f64,
}

impl Simulation {
    /// One column of the series by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = SERIES_COLUMNS.iter().position(|c| *c == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

/// Rows a streaming run ([`super::simulate_streaming`]) keeps before it hands them to its sink.
pub const STREAM_ROWS: usize = 4096;

/// Where a streaming run's recorded rows go, [`STREAM_ROWS`] at a time, in order.
pub type RowSink<'s> = &'s mut dyn FnMut(&[[f64; 24]]);
