//! End to end through the channel map: the ROS 2, protobuf and JSON files of
//! `tests/data/formats/` (one source recording in other layouts, units and signs), each read by
//! `bogieval sequences` with a `[channels.*]` map, give the same sequences and RMS as the
//! source itself.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/formats")
        .join(name)
        .display()
        .to_string()
}

/// `bogieval sequences FILE --format json` with `config` (TOML), parsed.
fn sequences(file: &str, config: &str) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, config).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_bogieval"))
        .args(["sequences", file, "--format", "json", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{file}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The channel maps of each file (what `generate_mcap.py` did to each channel, undone).
const MAPS: [(&str, &str); 3] = [
    (
        "ros2_blocks.mcap",
        r#"
[channels.axle1]
source = "/bogie/axlebox1/accel"
field = "data"
sign = -1
[channels.axle2]
source = "/bogie/axlebox2/accel"
field = "data"
[channels.frame1]
source = "/bogie/frame1/accel"
field = "data"
[channels.frame2]
source = "/bogie/frame2/raw"
field = "data"
[channels.speed]
source = "/gps/speed"
field = "data"
unit = "m/s"
"#,
    ),
    (
        "protobuf.mcap",
        r#"
[channels.axle1]
source = "/sensors/axle1"
field = "samples"
[channels.axle2]
source = "/sensors/axle2"
field = "samples"
[channels.frame1]
source = "/sensors/frame1"
field = "samples"
unit = "g"
[channels.frame2]
source = "/sensors/frame2"
field = "samples"
unit = "g"
sign = -1
[channels.speed]
source = "/gnss"
field = "ground.speed_knots"
unit = "knots"
"#,
    ),
    (
        "json_other.mcap",
        r#"
[channels.axle1]
source = "/rig/axle1"
field = "accel.z"
[channels.axle2]
source = "/rig/axle2"
field = "values"
[channels.frame1]
source = "/rig/frame1"
field = "values"
[channels.frame2]
source = "/rig/frame2"
field = "values"
[channels.speed]
source = "/rig/gnss"
field = "gnss.speed_kmh"
"#,
    ),
];

#[test]
fn other_layouts_give_the_sources_sequences_and_rms() {
    let want = sequences(&data("source.mcap"), "");
    let ws = want["sequences"].as_array().unwrap();
    assert_eq!(ws.len(), 2);
    for (file, map) in MAPS {
        let got = sequences(&data(file), map);
        let gs = got["sequences"].as_array().unwrap();
        assert_eq!(gs.len(), ws.len(), "{file}");
        assert_eq!(got["sample_rate_hz"], want["sample_rate_hz"], "{file}");
        for (g, w) in gs.iter().zip(ws) {
            for k in ["t_start_s", "t_end_s"] {
                assert_eq!(g[k], w[k], "{file} {k}");
            }
            let (gv, wv) = (
                g["speed_kmh"].as_f64().unwrap(),
                w["speed_kmh"].as_f64().unwrap(),
            );
            assert!((gv - wv).abs() < 1e-9 * wv, "{file}: speed {gv} vs {wv}");
            for c in ["axle1", "axle2", "frame1", "frame2"] {
                let (a, b) = (g["rms"][c].as_f64().unwrap(), w["rms"][c].as_f64().unwrap());
                // float32 fields and g conversions: about 1e-7 per sample.
                assert!((a - b).abs() < 1e-5 * b, "{file} {c}: RMS {a} vs {b}");
            }
        }
    }
}
