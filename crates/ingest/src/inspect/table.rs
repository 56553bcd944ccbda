//! `inspect` on a CSV or whitespace table: it describes any table it can parse, with no map
//! and no rate. What a read would refuse is said instead: a table without a time column is
//! described row by row (its columns, ranges and units, no rate or times) with what is
//! missing; a read that stops at a bad row keeps the figures of the rows before it and says
//! why it stopped.

use super::{Inspection, Tallies, Tally, assemble_inspection, props};
use crate::IngestError;
use crate::csv::columns::CsvColumns;
use crate::source::SignalFile;
use bogieval_core::config::Config;

/// The words for a table without time.
pub(crate) const NO_TIME: &str = "no time column: give `--rate`, a `time_step_column` or a `distance_column` (in `[channels]`) to read it; the signals are described row by row, without a rate or times";

/// Describe the CSV text `bytes` (see the module docs); `upto` gives pages back behind the
/// read.
pub(crate) fn inspect_table(
    bytes: &[u8],
    source: &str,
    cfg: &Config,
    upto: &(dyn Fn(usize) + Sync),
) -> Result<Inspection, IngestError> {
    let f = CsvColumns::open_to_describe(bytes, source, &cfg.channels)?.releasing(upto);
    let infos = f.signals();
    let all: Vec<usize> = (0..infos.len()).collect();
    let mut t = Tallies {
        t: vec![Tally::new(); infos.len()],
        since: 0,
        release: &|| {},
    };
    let mut warnings = Vec::new();
    match f.read(&all, &mut t) {
        Ok(end) => {
            warnings.extend(end.warnings);
            if let Some(d) = &end.damage {
                warnings.push(format!(
                    "damaged or cut short at byte {} ({}): the figures cover the data before it",
                    d.byte_offset, d.message
                ));
            }
        }
        Err(e) => warnings.push(format!(
            "a read stops here: {e}; the figures cover the rows before it"
        )),
    }
    let untimed = f.untimed();
    let mut ins = assemble_inspection(
        source,
        f.format_name(),
        f.start_ns(),
        props(f.properties()),
        infos,
        &t.t,
        warnings,
        cfg,
    );
    if untimed {
        ins.duration_s = None;
        for g in &mut ins.signals {
            g.rate_hz = None;
            g.start_s = None;
            g.duration_s = None;
            g.timing = "rows, no time";
        }
        ins.warnings.insert(0, NO_TIME.to_string());
    }
    Ok(ins)
}
