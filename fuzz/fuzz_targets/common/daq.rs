//! Shared by the TDMS and MDF4 fuzz targets: the sink that checks each piece, and the edits
//! the input drives on a committed test file.

use bogieval::ingest::IngestError;
use bogieval::ingest::source::{Piece, PieceSink, SignalFile};

/// Checks each piece: a block's rate positive and finite, a stamped piece's lengths equal.
pub struct Check {
    pub samples: usize,
}

impl PieceSink for Check {
    fn piece(&mut self, _signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        match piece {
            Piece::Block { rate_hz, values, .. } => {
                assert!(rate_hz.is_finite() && rate_hz > 0.0, "rate {rate_hz}");
                self.samples += values.len();
            }
            Piece::Stamped { t_ns, values } => {
                assert_eq!(t_ns.len(), values.len());
                self.samples += values.len();
            }
        }
        Ok(())
    }
}

/// Read every signal of an opened file into a [`Check`].
pub fn read_all(file: &dyn SignalFile) {
    let all: Vec<usize> = (0..file.signals().len()).collect();
    let mut sink = Check { samples: 0 };
    let _ = file.read(&all, &mut sink);
}

/// The bytes to open: the input after its first byte when that byte is even; else one of
/// `seeds` (picked by the first byte) edited by the rest of the input, 6 bytes an edit (a u32
/// offset modulo the length, and an xor mask for that byte and the next), a last short edit
/// cutting the file at its offset.
pub fn bytes_for(data: &[u8], seeds: &[&[u8]]) -> Option<Vec<u8>> {
    let (&mode, rest) = data.split_first()?;
    if mode % 2 == 0 {
        return Some(rest.to_vec());
    }
    let mut file = seeds[(mode as usize / 2) % seeds.len()].to_vec();
    for e in rest.chunks(6) {
        if e.len() < 6 {
            let cut = e.iter().fold(0usize, |a, &b| a * 256 + b as usize) % (file.len() + 1);
            file.truncate(cut);
            break;
        }
        let at = u32::from_le_bytes([e[0], e[1], e[2], e[3]]) as usize % file.len().max(1);
        if let Some(b) = file.get_mut(at) {
            *b ^= e[4] | 1;
        }
        if let Some(b) = file.get_mut(at + 1) {
            *b ^= e[5];
        }
    }
    Some(file)
}
