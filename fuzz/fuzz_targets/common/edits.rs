//! Byte edits driven by a fuzz input, for targets that start from a valid file.

/// Apply `edits` to `bytes`: each 5-byte edit is a u32 offset (mod the length) and an xor mask;
/// a zero mask means "cut here".
pub fn apply(bytes: &mut Vec<u8>, edits: &[u8]) {
    for e in edits.chunks_exact(5) {
        if bytes.is_empty() {
            break;
        }
        let off = u32::from_le_bytes([e[0], e[1], e[2], e[3]]) as usize % bytes.len();
        if e[4] == 0 {
            bytes.truncate(off);
        } else {
            bytes[off] ^= e[4];
        }
    }
}
