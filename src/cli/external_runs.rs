//! `--simulated-runs` and `--compare-builtin` of `validate`: another model's runs as the
//! simulated side.

use std::path::PathBuf;

/// `--simulated-runs DIR` and its companion.
#[derive(Debug, clap::Args)]
pub struct RunsArgs {
    /// Validate another model instead of the built-in one: DIR holds its simulation runs, one
    /// file per run (any format bogieval reads), each at one constant speed on its own
    /// synthetic track, mapped by the config's [simulated.channels] (the keys of [channels]);
    /// a run without a speed signal takes [simulated] speed_kmh. The runs are measured like
    /// recordings; per speed group, the runs with sequences within the group's speed window
    /// (mean +- segmentation.group_width_kmh / 2) are the simulated side, their mean's
    /// uncertainty from the runs' spread and number (a t interval over runs). A group without
    /// at least 2 runs at its speed is not judged. The report names the model "external: DIR".
    #[arg(long, value_name = "DIR", conflicts_with = "track_geometry")]
    pub simulated_runs: Option<PathBuf>,
    /// With --simulated-runs: also judge the built-in model at the reference level and show
    /// both side by side per group and channel; the external model's verdict sets the exit
    /// code, the built-in one is reference.
    #[arg(long, requires = "simulated_runs")]
    pub compare_builtin: bool,
}

impl RunsArgs {
    /// The library's options, when runs were given.
    pub fn options(&self) -> Option<bogieval::external_runs::RunsOptions> {
        self.simulated_runs
            .as_ref()
            .map(|dir| bogieval::external_runs::RunsOptions {
                dir: dir.clone(),
                compare_builtin: self.compare_builtin,
            })
    }
}
