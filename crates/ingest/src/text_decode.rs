//! Text files in the encodings recording cars export (`geometry.encoding`): bytes to a
//! `String`, and a byte that is not valid in the encoding named by its line.

use super::IngestError;
use bogieval_core::config::TextEncoding;

/// Decode `bytes` as `enc`. A UTF-8 or UTF-16 byte-order mark is dropped (and a UTF-16 one
/// decides the byte order; without it UTF-16 is read little-endian, as Windows writes it).
/// An undecodable byte is an error naming the line (1-based) and the byte's offset.
pub fn decode(bytes: &[u8], enc: TextEncoding, source: &str) -> Result<String, IngestError> {
    let (encoding, body) = match enc {
        TextEncoding::Utf8 => (
            encoding_rs::UTF_8,
            bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes),
        ),
        TextEncoding::Gbk => (encoding_rs::GBK, bytes),
        TextEncoding::Windows1252 => (encoding_rs::WINDOWS_1252, bytes),
        TextEncoding::Utf16 => match bytes {
            [0xFE, 0xFF, rest @ ..] => (encoding_rs::UTF_16BE, rest),
            [0xFF, 0xFE, rest @ ..] => (encoding_rs::UTF_16LE, rest),
            _ => (encoding_rs::UTF_16LE, bytes),
        },
    };
    let skipped = bytes.len() - body.len();
    if encoding == encoding_rs::UTF_8 {
        return match std::str::from_utf8(body) {
            Ok(s) => Ok(s.to_string()),
            Err(e) => {
                let good = &body[..e.valid_up_to()];
                let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
                Err(bad_byte(
                    source,
                    enc,
                    line,
                    skipped + e.valid_up_to(),
                    body[e.valid_up_to()],
                ))
            }
        };
    }
    let mut decoder = encoding.new_decoder_without_bom_handling();
    let cap = decoder
        .max_utf8_buffer_length_without_replacement(body.len())
        .unwrap_or(body.len().saturating_mul(3));
    let mut out = String::with_capacity(cap);
    let (result, read) = decoder.decode_to_string_without_replacement(body, &mut out, true);
    match result {
        encoding_rs::DecoderResult::InputEmpty => Ok(out),
        encoding_rs::DecoderResult::Malformed(bad, extra) => {
            let at = read - extra as usize - bad as usize;
            let line = 1 + out.matches('\n').count();
            Err(bad_byte(source, enc, line, skipped + at, body[at]))
        }
        // The output was sized for the worst case, so it cannot fill.
        encoding_rs::DecoderResult::OutputFull => Err(IngestError::format(
            source,
            format!("decoding as {}: output buffer too small", enc.name()),
        )),
    }
}

fn bad_byte(source: &str, enc: TextEncoding, line: usize, offset: usize, byte: u8) -> IngestError {
    IngestError::Text {
        file: source.to_string(),
        line,
        column: None,
        found: format!(
            "byte 0x{byte:02X} (file offset {offset}) that is not valid {}",
            enc.name()
        ),
        expected: "text in the file's encoding (set geometry.encoding: utf-8, gbk, \
                   windows-1252 or utf-16)"
            .to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_every_encoding_and_names_the_bad_line() {
        let text = "里程,Höhe links\n1,2\n";
        let (gbk, _, _) = encoding_rs::GBK.encode("里程,高程\n1,2\n");
        assert_eq!(
            decode(&gbk, TextEncoding::Gbk, "g").unwrap(),
            "里程,高程\n1,2\n"
        );
        let (w, _, _) = encoding_rs::WINDOWS_1252.encode("Höhe links\n");
        assert_eq!(w.as_ref(), b"H\xF6he links\n");
        assert_eq!(
            decode(&w, TextEncoding::Windows1252, "w").unwrap(),
            "Höhe links\n"
        );
        let mut le = vec![0xFF, 0xFE];
        let mut be = vec![0xFE, 0xFF];
        for u in text.encode_utf16() {
            le.extend(u.to_le_bytes());
            be.extend(u.to_be_bytes());
        }
        assert_eq!(decode(&le, TextEncoding::Utf16, "u").unwrap(), text);
        assert_eq!(decode(&be, TextEncoding::Utf16, "u").unwrap(), text);
        assert_eq!(decode(&le[2..], TextEncoding::Utf16, "u").unwrap(), text);
        let mut u8b = b"\xEF\xBB\xBF".to_vec();
        u8b.extend(text.as_bytes());
        assert_eq!(decode(&u8b, TextEncoding::Utf8, "u").unwrap(), text);

        // Windows-1252 read as UTF-8: the 0xF6 of line 3 is named.
        let e = decode(b"a,b\n1,2\nH\xF6he,3\n", TextEncoding::Utf8, "x.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.csv: line 3") && e.contains("0xF6"), "{e}");
        // A lone GBK lead byte at the end of line 2.
        let e = decode(b"a,b\n1,\x81\n", TextEncoding::Gbk, "g.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("0x81"), "{e}");
        // An unpaired UTF-16 surrogate on line 2.
        let mut bad: Vec<u8> = "a\n".encode_utf16().flat_map(u16::to_le_bytes).collect();
        bad.extend(0xD800u16.to_le_bytes());
        bad.extend(u16::from(b'x').to_le_bytes());
        let e = decode(&bad, TextEncoding::Utf16, "u.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2"), "{e}");
    }
}
