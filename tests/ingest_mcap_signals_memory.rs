//! Reading an MCAP file as signals streams: the peak heap while opening and reading (a
//! counting allocator) does not grow with the file's length, for ROS 2 CDR blocks, one
//! sensor_msgs/Imu per sample, protobuf blocks and JSON blocks of
//! another layout than bogieval's.

use bogieval::ingest::IngestError;
use bogieval::ingest::mcap::open_signals;
use bogieval::ingest::source::{Piece, PieceSink, SignalFile};

#[path = "alloc_support/mod.rs"]
mod alloc_support;
#[path = "support/mcap_layouts.rs"]
mod layouts;
use layouts::{Kind, TOPICS};

/// Counts the samples handed over, keeps none.
struct Count(u64);

impl PieceSink for Count {
    fn piece(&mut self, _: usize, p: Piece<'_>) -> Result<(), IngestError> {
        self.0 += match p {
            Piece::Block { values, .. } | Piece::Stamped { values, .. } => values.len() as u64,
        };
        Ok(())
    }
}

/// (samples read, peak heap while opening and reading, file bytes).
fn measure(kind: Kind, seconds: f64) -> (u64, usize, usize) {
    let bytes = layouts::write(kind, seconds, true);
    let mut sink = Count(0);
    let ((), peak) = alloc_support::peak_added(|| {
        let f = open_signals(&bytes, "m.mcap").unwrap();
        let wanted: Vec<usize> = TOPICS
            .iter()
            .map(|t| {
                f.signals()
                    .iter()
                    .position(|s| s.name == *t && s.field.as_deref() == Some(kind.field()))
                    .unwrap()
            })
            .collect();
        let end = f.read(&wanted, &mut sink).unwrap();
        assert_eq!(end.damage, None);
    });
    println!(
        "{kind:?} {seconds} s: file {:.1} MB, {} samples, peak heap {:.2} MB",
        bytes.len() as f64 / 1e6,
        sink.0,
        peak as f64 / 1e6
    );
    (sink.0, peak, bytes.len())
}

#[test]
fn memory_stays_flat_as_the_file_grows() {
    for (kind, short) in [
        (Kind::Ros2Blocks, 60.0),
        (Kind::ProtobufBlocks, 60.0),
        (Kind::JsonBlocks, 60.0),
        (Kind::Ros2Imu, 8.0),
    ] {
        let (n1, m1, f1) = measure(kind, short);
        let (n2, m2, f2) = measure(kind, short * 4.0);
        assert_eq!(n2, n1 * 4, "{kind:?}");
        assert!(f2 > 3 * f1, "{kind:?}");
        // Four times the file: the peak is the chunk buffers and batches, the same size.
        assert!(
            m2 < m1 + m1 / 4 + (1 << 20),
            "{kind:?}: {m1} B, then {m2} B"
        );
        assert!(m2 < 24 << 20, "{kind:?}: {m2} B");
    }
}
