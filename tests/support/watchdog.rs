//! The bogieval binary run under a watchdog, for the tests that feed it bad or damaged files:
//! a hang fails the test instead of stalling the suite, and a death by a signal (abort,
//! segfault) shows as exit code -1, never an expected one.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest a single run may take, s.
pub const WATCHDOG_S: u64 = 60;

/// What a run printed and how it ended.
pub struct Out {
    /// Exit code; -1 when killed by a signal.
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Run the binary in `dir` with `args`; fail the test if it runs past the watchdog. Output that
/// is not UTF-8 is kept, lossily.
pub fn run_in<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(dir: &Path, args: &[S]) -> Out {
    let mut child = Command::new(env!("CARGO_BIN_EXE_bogieval"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .env("RUST_BACKTRACE", "0")
        .spawn()
        .expect("spawn bogieval");
    let so = child.stdout.take().unwrap();
    let se = child.stderr.take().unwrap();
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = Vec::new();
            let _ = r.read_to_end(&mut s);
            String::from_utf8_lossy(&s).into_owned()
        })
    };
    let t_out = drain(Box::new(so));
    let t_err = drain(Box::new(se));
    let deadline = Instant::now() + Duration::from_secs(WATCHDOG_S);
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait for bogieval") {
            break st;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("bogieval {args:?} hung: killed after {WATCHDOG_S} s");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Out {
        code: status.code().unwrap_or(-1),
        stdout: t_out.join().unwrap(),
        stderr: t_err.join().unwrap(),
    }
}
