//! How a campaign ends, as the exit code reports it (the deterministic route's verdict maps onto
//! the same four states).

/// How a campaign ended, as the exit code reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Every check passed and every file was read (exit code 0).
    Passed,
    /// The comparison failed (exit code 1).
    Failed,
    /// Some input was unusable: a file could not be read, or no sequence was found
    /// (exit code 2; the report is still written for what could be used).
    BadInput,
    /// The campaign cannot decide (exit code 3).
    Inconclusive,
}

impl Status {
    /// The process exit code: 0 pass, 1 fail, 2 bad input, 3 inconclusive.
    pub fn exit_code(self) -> u8 {
        match self {
            Status::Passed => 0,
            Status::Failed => 1,
            Status::BadInput => 2,
            Status::Inconclusive => 3,
        }
    }
}
