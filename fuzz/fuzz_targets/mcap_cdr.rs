//! The ROS 2 schema parser and CDR walker: the input is a schema text and a payload (split at
//! the first NUL byte), or, when it starts with a byte below 4, one of four fixed schemas
//! (sensor_msgs/Imu, a block with a rate field, a message of strings, nested arrays and
//! fixed arrays, and a message of every primitive) and a payload. Every answer must be a value
//! or an error; a decoded array has whole elements.
#![no_main]

use bogieval::ingest::mcap::decode_message;
use libfuzzer_sys::fuzz_target;

const HEADER: &str = "===\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
const VEC3: &str = "===\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";

fn schema(pick: u8) -> (&'static str, String) {
    match pick {
        0 => (
            "sensor_msgs/msg/Imu",
            format!(
                "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] oc\n\
                 geometry_msgs/Vector3 angular_velocity\nfloat64[9] ac\n\
                 geometry_msgs/Vector3 linear_acceleration\nfloat64[9] lc\n{HEADER}\
                 ===\nMSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n{VEC3}"
            ),
        ),
        1 => (
            "bogie_msgs/msg/AccelBlock",
            format!("std_msgs/Header header\nfloat32 sample_rate\nfloat32[] data\n{HEADER}"),
        ),
        2 => (
            "a/msg/Mixed",
            format!(
                "std_msgs/Header header\nuint8 flag\nstring[] names\nwstring w\nPart[] parts\n\
                 Part[2] pair\nfloat64[<=4] few\nint16[3] trio\nuint64 stamp_ns\n{HEADER}\
                 ===\nMSG: a/Part\nstring s\nfloat64 x\nEmpty e\n===\nMSG: a/Empty\n"
            ),
        ),
        _ => (
            "a/msg/All",
            "bool b\nbyte y\nchar c\nint8 i8\nuint8 u8\nint16 i16\nuint16 u16\nint32 i32\n\
             uint32 u32\nint64 i64\nuint64 u64\nfloat32 f32\nfloat64 f64\nint64[] seq\n"
                .to_string(),
        ),
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let (name, text, payload): (String, String, &[u8]) = if first < 4 {
        let (n, t) = schema(first);
        (n.to_string(), t, rest)
    } else {
        let cut = data.iter().position(|&b| b == 0).unwrap_or(data.len());
        let text = String::from_utf8_lossy(&data[..cut]).into_owned();
        (
            "fuzz/msg/T".to_string(),
            text,
            data.get(cut + 1..).unwrap_or(&[]),
        )
    };
    if let Ok(m) = decode_message(&name, "ros2msg", text.as_bytes(), "cdr", payload) {
        for (path, values, _) in &m.fields {
            assert!(
                values.len() <= payload.len(),
                "{path}: more values than bytes"
            );
        }
    }
});
