//! The MCAP project's conformance suite (`../shared/mcap-conformance/`): every record layout a
//! writer may produce. None holds our channels, so each file must give the clean "no
//! acceleration channels" answer naming the topics present (or a clean format error), never a
//! panic or a success.

use bogieval::Config;
use bogieval::ingest::{IngestError, ReadOptions, read_recording};

#[path = "support/files.rs"]
mod files;

#[test]
fn every_conformance_file_gets_a_clean_answer() {
    let Some(files) = files::conformance_files() else {
        return;
    };
    let cfg = Config::default();
    let (mut no_channels, mut format) = (0, 0);
    for f in &files {
        let name = f.display().to_string();
        for strict in [false, true] {
            let r = std::panic::catch_unwind(|| {
                read_recording(f, &cfg, &ReadOptions { strict, gps: None })
            });
            let r = r.unwrap_or_else(|_| panic!("{name}: panicked"));
            match r {
                Ok(_) => panic!("{name}: read as a recording though it has none of our channels"),
                Err(e @ IngestError::NoChannels { .. }) => {
                    let m = e.to_string();
                    assert!(
                        m.starts_with(&format!(
                            "no acceleration channels found in {name}: topics present are "
                        )),
                        "{m}"
                    );
                    assert!(m.contains("expected `/accel/axle1`"), "{m}");
                    if !strict {
                        no_channels += 1;
                    }
                }
                // Files whose topics are not JSON go to the generic MCAP reader (ROS 2,
                // protobuf, JSON signals); it finds no signal the channel map names.
                Err(e @ IngestError::MissingChannel { .. }) => {
                    let m = e.to_string();
                    assert!(
                        m.starts_with(&format!("{name}: channel `axle1`"))
                            && m.contains("not found")
                            && m.contains("bogieval inspect"),
                        "{m}"
                    );
                    if !strict {
                        no_channels += 1;
                    }
                }
                Err(e @ IngestError::Format { .. }) => {
                    assert!(e.to_string().starts_with(&name), "{e}");
                    if !strict {
                        format += 1;
                    }
                }
                Err(e) => panic!("{name}: unexpected kind of error: {e}"),
            }
        }
    }
    println!(
        "{} files: {no_channels} without our channels, {format} format errors",
        files.len()
    );
    assert_eq!(no_channels + format, files.len());
}
