//! Progress reporting for long jobs, kept apart from any terminal library: the library calls
//! a [`Progress`], the CLI decides how (or whether) to show it.

use std::sync::atomic::{AtomicU64, Ordering};

/// Something that shows progress; the CLI shows a bar, the library's callers may show nothing.
pub trait Progress: Sync {
    /// A new stage with `total` steps.
    fn stage(&self, name: &str, total: u64);
    /// One step of the current stage done.
    fn step(&self);
    /// The current stage is over.
    fn finish(&self);
    /// A new stage counted in bytes, `total_bytes` in all (reading files: one long recording
    /// then moves as it is read, not 0/1 until it is done), advanced by
    /// [`Progress::advance`]. By default a plain stage of that many steps.
    fn stage_bytes(&self, name: &str, total_bytes: u64) {
        self.stage(name, total_bytes);
    }
    /// `bytes` more of a stage begun with [`Progress::stage_bytes`] done. By default nothing:
    /// a caller that shows only steps sees that stage end at [`Progress::finish`].
    fn advance(&self, bytes: u64) {
        let _ = bytes;
    }
}

/// Progress that shows nothing.
pub struct NoProgress;

impl Progress for NoProgress {
    fn stage(&self, _: &str, _: u64) {}
    fn step(&self) {}
    fn finish(&self) {}
}

/// One file's share of a byte-counted stage: turns the byte offsets a reader reaches (in any
/// order, from any thread) into [`Progress::advance`] calls that never go back and never
/// exceed the file's length.
pub struct FileBytes<'p> {
    progress: &'p dyn Progress,
    len: u64,
    done: AtomicU64,
}

impl<'p> FileBytes<'p> {
    /// A file of `len` bytes, none read yet.
    pub fn new(progress: &'p dyn Progress, len: u64) -> Self {
        FileBytes {
            progress,
            len,
            done: AtomicU64::new(0),
        }
    }

    /// The read has got to byte `offset` of the file.
    pub fn reached(&self, offset: u64) {
        let offset = offset.min(self.len);
        let before = self.done.fetch_max(offset, Ordering::Relaxed);
        if offset > before {
            self.progress.advance(offset - before);
        }
    }

    /// The file is done (read, or given up): the rest of its bytes count as done.
    pub fn finish(&self) {
        self.reached(self.len);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// Keeps what it was told.
    #[derive(Default)]
    struct Log(Mutex<Vec<String>>);

    impl Progress for Log {
        fn stage(&self, name: &str, total: u64) {
            self.0.lock().unwrap().push(format!("stage {name} {total}"));
        }
        fn step(&self) {}
        fn finish(&self) {}
        fn advance(&self, bytes: u64) {
            self.0.lock().unwrap().push(format!("+{bytes}"));
        }
    }

    #[test]
    fn file_bytes_only_move_forward_and_stop_at_the_length() {
        let log = Log::default();
        log.stage_bytes("reading", 100);
        let f = FileBytes::new(&log, 100);
        f.reached(30);
        f.reached(10); // a reader that reports an earlier byte later: nothing
        f.reached(30);
        f.reached(250); // past the end: up to the length
        f.finish();
        assert_eq!(
            *log.0.lock().unwrap(),
            ["stage reading 100", "+30", "+70"].map(String::from)
        );
    }

    /// A caller written before byte stages still works: the stage is a plain one and the
    /// bytes are not shown.
    #[test]
    fn the_defaults_keep_old_callers_working() {
        struct Steps(Mutex<Vec<u64>>);
        impl Progress for Steps {
            fn stage(&self, _: &str, total: u64) {
                self.0.lock().unwrap().push(total);
            }
            fn step(&self) {}
            fn finish(&self) {}
        }
        let s = Steps(Mutex::new(Vec::new()));
        s.stage_bytes("reading", 5000);
        s.advance(10);
        assert_eq!(*s.0.lock().unwrap(), [5000]);
        NoProgress.advance(3);
    }
}
