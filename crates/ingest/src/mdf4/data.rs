//! A data group's record bytes, block by block: a DT block, a DZ block (deflate, or
//! transposed deflate, inflated with `flate2`), or a list of them (DL, possibly behind an HL).
//!
//! One block is held at a time: a DT block is a slice of the mapped file; a DZ block is
//! inflated into a buffer that is reused. A DZ block's declared size is bounded by what its
//! compressed bytes can hold (deflate expands at most about 1032:1) and by [`MAX_BLOCK`], so a
//! damaged length cannot make the reader allocate more than that.

use super::blocks::{BadBlock, Block, HEADER, bad, block};
use std::io::Read;

/// The largest inflated data block accepted (writers use a few MB; asammdf 4 MB).
pub(super) const MAX_BLOCK: u64 = 256 << 20;

/// Where the walk through the data blocks is.
enum State {
    /// One block to give, then the end.
    Single(u64),
    /// In a DL list: the list block, the next entry in it.
    List {
        dl: u64,
        next: usize,
    },
    Done,
}

/// The data blocks of one data group, in order.
pub(super) struct Blocks<'a> {
    bytes: &'a [u8],
    state: State,
    /// Blocks visited, to stop a list that loops back on itself.
    visited: u64,
    inflated: Vec<u8>,
    /// Scratch space for undoing a transposition.
    scratch: Vec<u8>,
}

impl<'a> Blocks<'a> {
    /// The blocks behind link `first` (a DG's data link; 0: no data).
    pub fn new(bytes: &'a [u8], first: u64) -> Result<Blocks<'a>, BadBlock> {
        let mut state = State::Done;
        if first != 0 {
            let b = block(
                bytes,
                first,
                &[b"DT", b"DZ", b"DL", b"HL", b"DV", b"DI", b"RD"],
            )?;
            state = match &b.id {
                b"HL" => {
                    let zip = b.u8(2);
                    if zip > 1 {
                        return Err(bad(
                            first,
                            format!(
                                "##HL block at byte {first}: compression type {zip}, expected 0 (deflate) or 1 (transposed deflate)"
                            ),
                        ));
                    }
                    list_or_done(b.link(0))
                }
                b"DL" => list_or_done(first),
                b"DT" | b"DZ" | b"RD" => State::Single(first),
                _ => {
                    return Err(bad(
                        first,
                        format!(
                            "##{} block at byte {first}: column-oriented data (MDF 4.2 DV/DI) is not read",
                            b.name()
                        ),
                    ));
                }
            };
        }
        Ok(Blocks {
            bytes,
            state,
            visited: 0,
            inflated: Vec::new(),
            scratch: Vec::new(),
        })
    }

    /// The next data block: the byte where it ends in the file (for releasing the pages
    /// before it) and its record bytes; `Ok(None)` after the last.
    pub fn next_block(&mut self) -> Result<Option<(usize, &[u8])>, BadBlock> {
        loop {
            self.visited += 1;
            if self.visited > self.bytes.len() as u64 / 24 + 1 {
                return Err(bad(0, "the data lists loop back on themselves"));
            }
            match self.state {
                State::Done => return Ok(None),
                State::Single(at) => {
                    self.state = State::Done;
                    let block = self.data_block(at)?;
                    return Ok(Some((block.0, block.1.unwrap_or(&self.inflated))));
                }
                State::List { dl, next } => {
                    let b = block(self.bytes, dl, &[b"DL"])?;
                    let count = (b.u32(4) as usize).min(b.link_count().saturating_sub(1));
                    if next < count {
                        self.state = State::List { dl, next: next + 1 };
                        let at = b.link(1 + next);
                        if at == 0 {
                            continue;
                        }
                        let block = self.data_block(at)?;
                        return Ok(Some((block.0, block.1.unwrap_or(&self.inflated))));
                    }
                    self.state = list_or_done(b.link(0));
                }
            }
        }
    }

    /// Where the block ends in the file, and a DT block's bytes or `None` when it was a DZ
    /// block, now inflated into `self.inflated`.
    fn data_block(&mut self, at: u64) -> Result<(usize, Option<&'a [u8]>), BadBlock> {
        let b = block(self.bytes, at, &[b"DT", b"DZ", b"RD"])?;
        let end = at as usize + HEADER + b.links.len() + b.data.len();
        if &b.id != b"DZ" {
            return Ok((end, Some(b.data)));
        }
        self.inflate(&b)?;
        Ok((end, None))
    }

    fn inflate(&mut self, b: &Block<'_>) -> Result<(), BadBlock> {
        let at = b.at;
        let org = [b.u8(0), b.u8(1)];
        if &org != b"DT" && &org != b"RD" {
            return Err(bad(
                at,
                format!(
                    "##DZ block at byte {at} holds a ##{} block, expected ##DT",
                    String::from_utf8_lossy(&org)
                ),
            ));
        }
        let zip = b.u8(2);
        let columns = b.u32(4) as usize;
        let org_len = b.u64(8);
        let zlen = b.u64(16);
        let payload = b.data.get(24..).unwrap_or_default();
        if zlen > payload.len() as u64 {
            return Err(bad(
                at,
                format!(
                    "##DZ block at byte {at} declares {zlen} compressed bytes, it holds {}",
                    payload.len()
                ),
            ));
        }
        let limit = zlen.saturating_mul(1032).saturating_add(64).min(MAX_BLOCK);
        if org_len > limit {
            return Err(bad(
                at,
                format!(
                    "##DZ block at byte {at} declares {org_len} bytes inflated, more than its {zlen} compressed bytes can hold (or over {MAX_BLOCK})"
                ),
            ));
        }
        let out = &mut self.inflated;
        out.clear();
        let mut z = flate2::read::ZlibDecoder::new(&payload[..zlen as usize]).take(org_len);
        z.read_to_end(out)
            .map_err(|e| bad(at, format!("##DZ block at byte {at}: inflate failed: {e}")))?;
        if out.len() as u64 != org_len {
            return Err(bad(
                at,
                format!(
                    "##DZ block at byte {at} inflates to {} bytes, it declares {org_len}",
                    out.len()
                ),
            ));
        }
        match zip {
            0 => Ok(()),
            1 if columns > 0 => {
                untranspose(out, columns, &mut self.scratch);
                Ok(())
            }
            _ => Err(bad(
                at,
                format!(
                    "##DZ block at byte {at}: compression type {zip} with parameter {columns}, expected 0 (deflate) or 1 (transposed deflate, columns > 0)"
                ),
            )),
        }
    }
}

fn list_or_done(dl: u64) -> State {
    if dl == 0 {
        State::Done
    } else {
        State::List { dl, next: 0 }
    }
}

/// Undo the transposition of a transposed-deflate DZ block in place: the first
/// `rows * columns` bytes were stored column by column (byte 0 of every record, then byte 1,
/// ...); the remainder is as it was.
pub(super) fn untranspose(data: &mut [u8], columns: usize, scratch: &mut Vec<u8>) {
    let rows = data.len() / columns;
    if rows < 2 || columns < 2 {
        return;
    }
    let n = rows * columns;
    scratch.clear();
    scratch.extend_from_slice(&data[..n]);
    for (c, col) in scratch.chunks_exact(rows).enumerate() {
        for (r, &v) in col.iter().enumerate() {
            data[r * columns + c] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn untranspose_restores_records_and_keeps_the_tail() {
        // 3 records of 2 bytes (a1 a2, b1 b2, c1 c2) stored as columns, plus a tail byte.
        let mut d = vec![b'a', b'b', b'c', b'1', b'2', b'3', b'z'];
        untranspose(&mut d, 2, &mut Vec::new());
        assert_eq!(&d, b"a1b2c3z");
    }
}
