//! Progress reporting for long jobs, kept apart from any terminal library: the library calls
//! a [`Progress`], the CLI decides how (or whether) to show it.

/// Something that shows progress; the CLI shows a bar, the library's callers may show nothing.
pub trait Progress: Sync {
    /// A new stage with `total` steps.
    fn stage(&self, name: &str, total: u64);
    /// One step of the current stage done.
    fn step(&self);
    /// The current stage is over.
    fn finish(&self);
}

/// Progress that shows nothing.
pub struct NoProgress;

impl Progress for NoProgress {
    fn stage(&self, _: &str, _: u64) {}
    fn step(&self) {}
    fn finish(&self) {}
}
