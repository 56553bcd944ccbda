//! `sequences.csv`: one row per sequence; the `sequences --format csv` listing writes the same
//! columns with the same writer ([`write_sequences`]).
//!
//! Columns: `index, file, t_start_s, t_end_s, speed_kmh, speed_spread_kmh, band_lo_hz,
//! band_hi_hz, axle1_rms_mps2, axle2_rms_mps2, frame1_rms_mps2, frame2_rms_mps2, group`.
//! Numbers are written in full (shortest form that reads back to the same `f64`); `group` is
//! empty for a sequence in no group. Quoting follows RFC 4180 (the `csv` crate).

use super::{OutputFile, ReportError, ReportFormat, SequenceRow, ValidationReport};

/// The header row.
pub const COLUMNS: [&str; 13] = [
    "index",
    "file",
    "t_start_s",
    "t_end_s",
    "speed_kmh",
    "speed_spread_kmh",
    "band_lo_hz",
    "band_hi_hz",
    "axle1_rms_mps2",
    "axle2_rms_mps2",
    "frame1_rms_mps2",
    "frame2_rms_mps2",
    "group",
];

/// The sequences table, `sequences.csv`.
pub struct SequencesCsv;

/// The CSV bytes.
pub fn render_csv(r: &ValidationReport) -> Result<Vec<u8>, ReportError> {
    write_sequences(&r.sequences).map_err(|e| ReportError::render("sequences CSV", e))
}

/// [`COLUMNS`] and one row per sequence: the writer of `sequences.csv` and of the
/// `sequences --format csv` listing.
pub fn write_sequences(rows: &[SequenceRow]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(COLUMNS)?;
    for q in rows {
        let num = |v: f64| v.to_string();
        w.write_record([
            q.index.to_string(),
            q.file.clone(),
            num(q.t_start_s),
            num(q.t_end_s),
            num(q.speed_kmh),
            num(q.speed_spread_kmh),
            num(q.band_lo_hz),
            num(q.band_hi_hz),
            num(q.rms_mps2.axle1),
            num(q.rms_mps2.axle2),
            num(q.rms_mps2.frame1),
            num(q.rms_mps2.frame2),
            q.group.clone().unwrap_or_default(),
        ])?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

impl ReportFormat for SequencesCsv {
    fn name(&self) -> &str {
        "sequences CSV"
    }

    fn render(&self, r: &ValidationReport) -> Result<Vec<OutputFile>, ReportError> {
        Ok(vec![OutputFile {
            path: "sequences.csv".into(),
            bytes: render_csv(r)?,
        }])
    }
}
