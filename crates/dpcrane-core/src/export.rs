//! A plan on a fixed time grid, in the forms a PLC table or a robot trajectory message
//! takes: CSV, JSON shaped like a ROS `trajectory_msgs/JointTrajectory` (joints
//! `trolley` and `hoist`), and a MATLAB MAT-file (level 5, one column vector per
//! quantity). Pure formatting: the caller writes the bytes.
//!
//! Row k is the plan's reference at t_k = k / rate exactly (k = 0, 1, …, ⌈T*·rate⌉, so
//! the last row is at or after T*, where the crane rests at the target): the trolley
//! position x, velocity ẋ and acceleration ẍ, the hoist rope length l1 with l̇1 and l̈1,
//! and the feedforward forces fx, fl of eqs (1)–(2).

use std::fmt::Write as _;

use crate::error::MAX_SAMPLES;
use crate::plan::Plan;
use crate::{Error, Result, Violation};

/// The columns of an exported table, in order (CSV header, Python keys, MAT variables).
pub const EXPORT_COLUMNS: [&str; 9] = [
    "t",
    "trolley_position",
    "trolley_velocity",
    "trolley_acceleration",
    "hoist_position",
    "hoist_velocity",
    "hoist_acceleration",
    "trolley_force",
    "hoist_force",
];

/// The plan at a fixed rate: `rows[k]` holds the [`EXPORT_COLUMNS`] at t = k / `rate`.
#[derive(Debug, Clone, PartialEq)]
pub struct RateTable {
    /// Samples per second, Hz.
    pub rate: f64,
    /// One row per sample time.
    pub rows: Vec<[f64; 9]>,
}

/// The plan sampled at `rate` Hz (module docs). `rate` must be finite and > 0 and give at
/// most 10⁸ rows over T*.
pub fn at_rate(plan: &Plan, rate: f64) -> Result<RateTable> {
    let last = (plan.transport_time * rate).ceil();
    if !(rate.is_finite() && rate > 0.0 && last < MAX_SAMPLES as f64) {
        return Err(Error::Invalid(vec![Violation::number(
            "rate",
            rate,
            format!(
                "must be finite, > 0 and give at most 1e8 rows over T* = {} s",
                plan.transport_time
            ),
        )]));
    }
    let rows = (0..=last as usize)
        .map(|k| {
            let t = k as f64 / rate;
            let r = plan.reference(t);
            [
                t, r.x[0], r.x[1], r.x[2], r.l1[0], r.l1[1], r.l1[2], r.force[0], r.force[1],
            ]
        })
        .collect();
    Ok(RateTable { rate, rows })
}

impl RateTable {
    /// The table as CSV: the [`EXPORT_COLUMNS`] header, then one line per row (numbers
    /// in shortest round-trip form).
    pub fn to_csv(&self) -> String {
        let mut s = EXPORT_COLUMNS.join(",");
        s.push('\n');
        for row in &self.rows {
            let line: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }

    /// The table as JSON shaped like a ROS `JointTrajectory`: `joint_names` `["trolley",
    /// "hoist"]` and one point per row with `time_from_start` (s), `positions` (m),
    /// `velocities` (m/s), `accelerations` (m/s²) and `effort` (the feedforward forces,
    /// N); `rate` (Hz) beside them.
    pub fn to_json(&self) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "{{\n  \"rate\": {:?},\n  \"joint_names\": [\"trolley\", \"hoist\"],\n  \"points\": [",
            self.rate
        );
        for (i, r) in self.rows.iter().enumerate() {
            let sep = if i == 0 { "" } else { "," };
            let _ = write!(
                s,
                "{sep}\n    {{\"time_from_start\": {:?}, \"positions\": [{:?}, {:?}], \"velocities\": [{:?}, {:?}], \"accelerations\": [{:?}, {:?}], \"effort\": [{:?}, {:?}]}}",
                r[0], r[1], r[4], r[2], r[5], r[3], r[6], r[7], r[8]
            );
        }
        s.push_str("\n  ]\n}\n");
        s
    }

    /// The table as a MATLAB level-5 MAT-file (little endian): one n×1 double variable
    /// per [`EXPORT_COLUMNS`] entry and the 1×1 `rate`.
    pub fn to_mat(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let mut text = format!(
            "MATLAB 5.0 MAT-file, written by dpcrane {}",
            env!("CARGO_PKG_VERSION")
        )
        .into_bytes();
        text.resize(116, b' ');
        out.extend_from_slice(&text);
        out.extend_from_slice(&[0u8; 8]); // no subsystem data
        out.extend_from_slice(&0x0100u16.to_le_bytes());
        out.extend_from_slice(b"IM");
        for (j, name) in EXPORT_COLUMNS.iter().enumerate() {
            let column: Vec<f64> = self.rows.iter().map(|r| r[j]).collect();
            mat_double(&mut out, name, &column);
        }
        mat_double(&mut out, "rate", &[self.rate]);
        out
    }
}

/// MAT-file data types and the double class (MATLAB's "MAT-File Format", level 5).
const MI_INT8: u32 = 1;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;
const MX_DOUBLE_CLASS: u32 = 6;

/// Appends one data element: its tag (type, byte count) and data, padded to 8 bytes.
fn element(out: &mut Vec<u8>, kind: u32, data: &[u8]) {
    out.extend_from_slice(&kind.to_le_bytes());
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    out.resize(out.len().next_multiple_of(8), 0);
}

/// Appends an n×1 real double matrix named `name`.
fn mat_double(out: &mut Vec<u8>, name: &str, values: &[f64]) {
    let mut body = Vec::new();
    let flags: Vec<u8> = [MX_DOUBLE_CLASS, 0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    element(&mut body, MI_UINT32, &flags);
    let dims: Vec<u8> = [values.len() as i32, 1]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    element(&mut body, MI_INT32, &dims);
    element(&mut body, MI_INT8, name.as_bytes());
    let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    element(&mut body, MI_DOUBLE, &data);
    element(out, MI_MATRIX, &body);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn rows_are_the_reference_at_exact_multiples_of_the_step() {
        let p = crate::plan(&Scenario::paper()).unwrap();
        let t = at_rate(&p, 100.0).unwrap();
        assert_eq!(t.rows.len(), (p.transport_time * 100.0).ceil() as usize + 1);
        for (k, row) in t.rows.iter().enumerate() {
            // t_k = k / 100: the double nearest k · 0.01 s, never an accumulated sum.
            assert_eq!(row[0], k as f64 / 100.0);
            let r = p.reference(row[0]);
            assert_eq!(
                row[1..],
                [r.x[0], r.x[1], r.x[2], r.l1[0], r.l1[1], r.l1[2], r.force[0], r.force[1]]
            );
        }
        let last = t.rows.last().unwrap();
        assert!(last[0] >= p.transport_time && (last[1] - 1.5).abs() < 1e-12);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e12] {
            assert!(at_rate(&p, bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn csv_json_and_mat_hold_the_rows() {
        let p = crate::plan(&Scenario::paper()).unwrap();
        let t = at_rate(&p, 10.0).unwrap();
        let csv = t.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], EXPORT_COLUMNS.join(","));
        assert_eq!(lines.len(), t.rows.len() + 1);
        let back: Vec<f64> = lines[5].split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(back, t.rows[4]);
        let json: serde_json::Value = serde_json::from_str(&t.to_json()).unwrap();
        let pt = &json["points"][4];
        assert_eq!(pt["time_from_start"].as_f64(), Some(t.rows[4][0]));
        assert_eq!(pt["positions"][1].as_f64(), Some(t.rows[4][4]));
        assert_eq!(pt["effort"][0].as_f64(), Some(t.rows[4][7]));
        let mat = t.to_mat();
        assert_eq!(&mat[126..128], b"IM");
        // Every element after the header is 8-byte aligned; 10 variables.
        let mut at = 128;
        let mut n = 0;
        while at < mat.len() {
            let len = u32::from_le_bytes(mat[at + 4..at + 8].try_into().unwrap()) as usize;
            assert_eq!(
                u32::from_le_bytes(mat[at..at + 4].try_into().unwrap()),
                MI_MATRIX
            );
            at += 8 + len.next_multiple_of(8);
            n += 1;
        }
        assert_eq!((at, n), (mat.len(), EXPORT_COLUMNS.len() + 1));
    }
}
