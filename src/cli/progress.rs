//! Progress bars on stderr (indicatif hides them when stderr is not a terminal, so piped and
//! CI output stays clean).

use bogieval::progress::Progress;
use indicatif::{ProgressBar, ProgressStyle};
use std::sync::Mutex;

/// A bar per stage of a long job.
pub struct Bar {
    bar: Mutex<Option<ProgressBar>>,
}

impl Bar {
    pub fn new() -> Bar {
        Bar {
            bar: Mutex::new(None),
        }
    }
}

impl Progress for Bar {
    fn stage(&self, name: &str, total: u64) {
        let pb = ProgressBar::new(total);
        pb.set_style(
            ProgressStyle::with_template("{msg:>20} [{bar:40}] {pos}/{len} {elapsed}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        pb.set_message(name.to_string());
        *self.bar.lock().expect("progress lock") = Some(pb);
    }

    fn step(&self) {
        if let Some(pb) = self.bar.lock().expect("progress lock").as_ref() {
            pb.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(pb) = self.bar.lock().expect("progress lock").take() {
            pb.finish_and_clear();
        }
    }

    /// Bytes read of all, the read rate and the time left: one long file moves as it is read.
    fn stage_bytes(&self, name: &str, total_bytes: u64) {
        let pb = ProgressBar::new(total_bytes);
        pb.set_style(
            ProgressStyle::with_template(
                "{msg:>20} [{bar:40}] {bytes}/{total_bytes} {bytes_per_sec}, {eta} left",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        pb.set_message(name.to_string());
        // Redrawn on a clock too, so the rate and the time left move between the readers'
        // reports (every few MB).
        pb.enable_steady_tick(std::time::Duration::from_millis(250));
        *self.bar.lock().expect("progress lock") = Some(pb);
    }

    fn advance(&self, bytes: u64) {
        if let Some(pb) = self.bar.lock().expect("progress lock").as_ref() {
            pb.inc(bytes);
        }
    }
}

/// A spinner with a message, for one long step whose length is not known in advance.
pub fn spinner(message: String) -> ProgressBar {
    let pb = ProgressBar::new_spinner();
    pb.set_style(
        ProgressStyle::with_template("{spinner} {msg} {elapsed}").expect("valid template"),
    );
    pb.set_message(message);
    pb.enable_steady_tick(std::time::Duration::from_millis(120));
    pb
}
