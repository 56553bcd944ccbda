//! CSV writer: one row per sample that holds data, times `i / rate` in s.
//!
//! Values are written as the shortest decimal that reads back to the same f32, times as the
//! shortest decimal of the f64 `i / rate`, so a file read back gives the same samples. Rows where
//! all four channels are NaN (gaps) are left out, so the reader sees the gap again; a NaN in
//! some channels only is written as `NaN`. Each speed sample goes on the row nearest its time
//! (within half a sample); the cell is empty on other rows.

use crate::IngestError;
use bogieval_core::channel::{CHANNELS, Channel};
use bogieval_core::config::ChannelsConfig;
use bogieval_core::recording::Recording;
use std::fmt::Write as _;
use std::io::Write;

/// How [`write()`](fn@write) formats the file.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvWriteOptions {
    /// Cell delimiter: `b','`, `b';'` or `b'\t'`.
    pub delimiter: u8,
    /// Write decimal commas (`0,125`); only with `;` or tab.
    pub decimal_comma: bool,
    /// Add the sparse speed column.
    pub speed_column: bool,
    /// Column names.
    pub channels: ChannelsConfig,
}

impl Default for CsvWriteOptions {
    fn default() -> Self {
        CsvWriteOptions {
            delimiter: b',',
            decimal_comma: false,
            speed_column: true,
            channels: ChannelsConfig::default(),
        }
    }
}

fn column_name(cfg: &ChannelsConfig, c: Channel) -> &str {
    match c {
        Channel::Axle1 => &cfg.axle1_column,
        Channel::Axle2 => &cfg.axle2_column,
        Channel::Frame1 => &cfg.frame1_column,
        Channel::Frame2 => &cfg.frame2_column,
    }
}

/// Write `rec` as CSV.
pub fn write(
    rec: &Recording,
    mut out: impl Write,
    opts: &CsvWriteOptions,
) -> Result<(), IngestError> {
    let werr = |message: String| IngestError::Write {
        file: rec.source.clone(),
        message,
    };
    if !matches!(opts.delimiter, b',' | b';' | b'\t') {
        return Err(werr(format!(
            "delimiter `{}`, expected `,`, `;` or tab",
            opts.delimiter as char
        )));
    }
    if opts.decimal_comma && opts.delimiter == b',' {
        return Err(werr(
            "a decimal comma with the `,` delimiter would be ambiguous; use `;` or tab".into(),
        ));
    }
    if rec.sample_rate_hz.is_nan() || rec.sample_rate_hz <= 0.0 {
        return Err(werr(format!(
            "sample rate {} Hz, expected a positive rate",
            rec.sample_rate_hz
        )));
    }
    let rate = rec.sample_rate_hz;
    let n = rec.len();
    let d = opts.delimiter as char;
    let cfg = &opts.channels;
    let mut speed_at: Vec<(usize, f64)> = Vec::new();
    if opts.speed_column {
        for s in &rec.speed {
            let i = (s.t_s * rate).round();
            if i < 0.0 || i >= n as f64 {
                return Err(werr(format!(
                    "speed sample at t = {} s lies outside the recording (0 to {} s); a CSV row needs acceleration samples",
                    s.t_s,
                    n as f64 / rate
                )));
            }
            let i = i as usize;
            if rec.accel.iter().all(|(_, v)| v[i].is_nan()) {
                return Err(werr(format!(
                    "speed sample at t = {} s falls in a gap of the acceleration data",
                    s.t_s
                )));
            }
            speed_at.push((i, s.speed_kmh));
        }
        speed_at.sort_by_key(|p| p.0);
        if let Some(w) = speed_at.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(werr(format!(
                "two speed samples fall on the row of sample {}; the CSV grid cannot hold both",
                w[0].0
            )));
        }
    }
    let mut line = String::with_capacity(128);
    line.push_str(&cfg.time_column);
    for c in CHANNELS {
        line.push(d);
        line.push_str(column_name(cfg, c));
    }
    if opts.speed_column {
        line.push(d);
        line.push_str(&cfg.speed_column);
    }
    line.push('\n');
    let mut buf: Vec<u8> = Vec::with_capacity(1 << 16);
    buf.extend_from_slice(line.as_bytes());
    let mut sp = speed_at.iter().peekable();
    let mut cell = String::new();
    let push = |line: &mut String, cell: &str| {
        if opts.decimal_comma {
            line.push_str(&cell.replacen('.', ",", 1));
        } else {
            line.push_str(cell);
        }
    };
    for i in 0..n {
        if rec.accel.iter().all(|(_, v)| v[i].is_nan()) {
            continue;
        }
        line.clear();
        cell.clear();
        write!(cell, "{}", i as f64 / rate).unwrap();
        push(&mut line, &cell);
        for c in CHANNELS {
            line.push(d);
            cell.clear();
            write!(cell, "{}", rec.accel.get(c)[i]).unwrap();
            push(&mut line, &cell);
        }
        if opts.speed_column {
            line.push(d);
            if let Some(&&(j, v)) = sp.peek()
                && j == i
            {
                cell.clear();
                write!(cell, "{v}").unwrap();
                push(&mut line, &cell);
                sp.next();
            }
        }
        line.push('\n');
        buf.extend_from_slice(line.as_bytes());
        if buf.len() > 1 << 16 {
            out.write_all(&buf).map_err(|e| werr(e.to_string()))?;
            buf.clear();
        }
    }
    out.write_all(&buf).map_err(|e| werr(e.to_string()))?;
    out.flush().map_err(|e| werr(e.to_string()))?;
    Ok(())
}
