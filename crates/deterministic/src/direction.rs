//! A recording whose chainage falls along the run (`--chainage-direction decreasing`: the
//! train ran towards lower kilometres).
//!
//! The route works in the distance run, `u`; with a falling chainage `c = start - s`, so the
//! route runs on the mirrored line `u = -c` (the geometry's points negated and reversed, the
//! start negated), where the chainage grows with the run as it always does, and every
//! chainage in the result is mirrored back (`c = -u`) so the report speaks the file's
//! chainage. An offset found by the alignment is a shift of the chainage, so it changes sign
//! too.

use super::{DeterministicError, DeterministicOptions, DeterministicResult};
use bogieval_core::config::Config;
use bogieval_core::recording::Recording;
use bogieval_ingest::geometry::TrackGeometry;
use serde::Serialize;

/// How the recording's chainage moves with the distance run from `--chainage-start`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ChainageDirection {
    /// Chainage = start + distance run (the default).
    #[default]
    Increasing,
    /// Chainage = start - distance run.
    Decreasing,
}

impl ChainageDirection {
    /// Parse `increasing` or `decreasing`.
    pub fn parse(s: &str) -> Result<ChainageDirection, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "increasing" => Ok(ChainageDirection::Increasing),
            "decreasing" => Ok(ChainageDirection::Decreasing),
            other => Err(format!(
                "chainage direction `{other}`: expected `increasing` (the chainage grows with \
                 the distance run) or `decreasing` (it falls)"
            )),
        }
    }

    /// The word the report uses.
    pub fn name(self) -> &'static str {
        match self {
            ChainageDirection::Increasing => "increasing",
            ChainageDirection::Decreasing => "decreasing",
        }
    }
}

/// The geometry on the mirrored line `u = -c`, in increasing `u`.
pub fn mirrored(geometry: &TrackGeometry) -> TrackGeometry {
    let mut g = geometry.clone();
    g.chainage_m = geometry.chainage_m.iter().rev().map(|c| -c).collect();
    g.level_m = geometry.level_m.iter().rev().copied().collect();
    g
}

/// Run the route with the chainage falling along the run (see the module docs).
pub(super) fn run_decreasing(
    cfg: &Config,
    rec: &Recording,
    geometry: &TrackGeometry,
    opts: &DeterministicOptions,
) -> Result<DeterministicResult, DeterministicError> {
    let r = super::run(cfg, rec, &mirrored(geometry), &mirrored_options(opts))?;
    Ok(mirror_back(r, opts))
}

/// The options on the mirrored line: the start negated, the chainage increasing.
pub(super) fn mirrored_options(opts: &DeterministicOptions) -> DeterministicOptions {
    DeterministicOptions {
        chainage_start_m: -opts.chainage_start_m,
        direction: ChainageDirection::Increasing,
        ..opts.clone()
    }
}

/// A result on the mirrored line in the file's chainage again (`opts`: the user's options).
pub(super) fn mirror_back(
    mut r: DeterministicResult,
    opts: &DeterministicOptions,
) -> DeterministicResult {
    let g = &mut r.geometry;
    (g.chainage_from_m, g.chainage_to_m) = (-g.chainage_to_m, -g.chainage_from_m);
    for gap in &mut g.gaps {
        (gap.from_m, gap.to_m) = (-gap.to_m, -gap.from_m);
    }
    g.gaps.reverse();
    g.chainage_direction = ChainageDirection::Decreasing;
    let a = &mut r.alignment;
    a.chainage_start_m = opts.chainage_start_m;
    a.offset_m = -a.offset_m;
    a.curve_offset_m.iter_mut().for_each(|o| *o = -*o);
    a.curve_offset_m.reverse();
    a.curve_correlation.reverse();
    r.alignment_offset_m = -r.alignment_offset_m;
    for s in &mut r.sequences {
        s.chainage_start_m = -s.chainage_start_m;
        s.chainage_end_m = -s.chainage_end_m;
        s.offset_m = -s.offset_m;
    }
    r.notes.push(format!(
        "The chainage falls along the run (--chainage-direction decreasing): axle 1 is at \
         chainage {} m minus the distance run; the route ran on the mirrored line (chainage \
         negated), and the chainages and offsets reported here are the file's.",
        opts.chainage_start_m
    ));
    r
}

/// [`super::estimate::estimate_track`] with the chainage growing or falling along the run:
/// a falling one is estimated on the mirrored line and mirrored back, so the profile, its
/// stretches and its sections are in the recording's own chainage, in increasing order.
pub fn estimate_track_directed(
    cfg: &Config,
    rec: &Recording,
    chainage_start_m: f64,
    direction: ChainageDirection,
) -> Result<super::estimate::EstimatedTrack, DeterministicError> {
    if direction == ChainageDirection::Increasing {
        return super::estimate::estimate_track(cfg, rec, chainage_start_m);
    }
    let mut e = super::estimate::estimate_track(cfg, rec, -chainage_start_m)?;
    e.chainage_m = e.chainage_m.iter().rev().map(|c| -c).collect();
    e.level_m.reverse();
    for s in &mut e.stretches {
        (s.chainage_from_m, s.chainage_to_m) = (-s.chainage_to_m, -s.chainage_from_m);
    }
    for s in &mut e.sections {
        (s.from_m, s.to_m) = (-s.to_m, -s.from_m);
    }
    e.sections.reverse();
    Ok(e)
}
