//! A replay handed to `verify`, `info` or `plot` is untrusted input. Before the `mcap` crate
//! reads anything (its 0.26 readers trust lengths in the file: a crafted MessageIndex length
//! panics them, one flipped bit made them allocate exabytes), this walk checks the whole file
//! with every length bounded by the bytes that are there: magic at both ends, each top-level
//! record inside the file, each chunk's size bounded and its CRC over the decompressed
//! records, the records inside each chunk, the data-section CRC, the summary CRC, and each
//! attachment's CRC. Only a file that passes is handed to the crate.

use super::ReplayError;

const MAGIC: &[u8] = b"\x89MCAP0\r\n";
const OP_FOOTER: u8 = 0x02;
const OP_CHUNK: u8 = 0x06;
const OP_ATTACHMENT: u8 = 0x09;
const OP_DATA_END: u8 = 0x0F;

/// The largest replay sortie reads (1 GiB).
pub const MAX_REPLAY_BYTES: usize = 1 << 30;
/// The largest decompressed chunk sortie reads (64 MiB; sortie writes 256 KiB chunks).
pub const MAX_CHUNK_BYTES: u64 = 64 << 20;

fn corrupt(what: impl Into<String>) -> ReplayError {
    ReplayError::Corrupt(what.into())
}

/// A bounded little-endian reader over one slice.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }
    fn take(&mut self, n: u64, what: &str) -> Result<&'a [u8], ReplayError> {
        let left = (self.bytes.len() - self.at) as u64;
        if n > left {
            return Err(corrupt(format!("{what}: claims {n} bytes where {left} remain")));
        }
        let out = &self.bytes[self.at..self.at + n as usize];
        self.at += n as usize;
        Ok(out)
    }
    fn u8(&mut self, what: &str) -> Result<u8, ReplayError> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> Result<u32, ReplayError> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().expect("4 bytes")))
    }
    fn u64(&mut self, what: &str) -> Result<u64, ReplayError> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().expect("8 bytes")))
    }
    fn done(&self) -> bool {
        self.at == self.bytes.len()
    }
}

/// One record: (opcode, offset of the record in its slice, body).
fn next_record<'a>(c: &mut Cursor<'a>, place: &str) -> Result<(u8, usize, &'a [u8]), ReplayError> {
    let start = c.at;
    let opcode = c.u8(place)?;
    let length = c.u64(place)?;
    let body = c.take(length, &format!("{place}: record 0x{opcode:02x} at byte {start}"))?;
    Ok((opcode, start, body))
}

/// Checks the whole file; `Ok` means every length is inside the file and every CRC matches.
pub fn check(bytes: &[u8]) -> Result<(), ReplayError> {
    if bytes.len() > MAX_REPLAY_BYTES {
        return Err(corrupt(format!("{} bytes, more than the {MAX_REPLAY_BYTES}-byte limit", bytes.len())));
    }
    if bytes.len() < 2 * MAGIC.len() || !bytes.starts_with(MAGIC) || !bytes.ends_with(MAGIC) {
        return Err(corrupt("not an MCAP file (magic bytes missing at the start or the end)"));
    }
    let records = &bytes[MAGIC.len()..bytes.len() - MAGIC.len()];
    let mut c = Cursor::new(records);
    let mut footer_seen = false;
    while !c.done() {
        let (opcode, start, body) = next_record(&mut c, "file")?;
        let file_offset = start + MAGIC.len();
        match opcode {
            OP_CHUNK => check_chunk(body, file_offset)?,
            OP_ATTACHMENT => check_attachment(body, file_offset)?,
            OP_DATA_END => {
                let crc = Cursor::new(body).u32("data end")?;
                if crc != 0 && crc != crc32fast::hash(&bytes[..file_offset]) {
                    return Err(corrupt("data section: CRC mismatch"));
                }
            }
            OP_FOOTER => {
                check_footer(bytes, body, file_offset)?;
                footer_seen = true;
                if !c.done() {
                    return Err(corrupt(format!("records after the footer at byte {file_offset}")));
                }
            }
            _ => {}
        }
    }
    if !footer_seen {
        return Err(corrupt("no footer: the file was cut short"));
    }
    Ok(())
}

fn check_chunk(body: &[u8], offset: usize) -> Result<(), ReplayError> {
    let place = format!("chunk at byte {offset}");
    let mut c = Cursor::new(body);
    c.u64(&place)?; // message start time
    c.u64(&place)?; // message end time
    let size = c.u64(&place)?;
    let crc = c.u32(&place)?;
    let compression_len = c.u32(&place)?;
    let compression = c.take(u64::from(compression_len), &place)?;
    let records_len = c.u64(&place)?;
    let data = c.take(records_len, &place)?;
    if size > MAX_CHUNK_BYTES {
        return Err(corrupt(format!("{place}: {size} bytes decompressed, more than the {MAX_CHUNK_BYTES} limit")));
    }
    let records = match compression {
        b"" => data.to_vec(),
        b"zstd" => zstd::bulk::decompress(data, size as usize).map_err(|e| corrupt(format!("{place}: zstd: {e}")))?,
        other => {
            return Err(corrupt(format!(
                "{place}: compression `{}` is not one sortie writes",
                String::from_utf8_lossy(other)
            )));
        }
    };
    if records.len() as u64 != size {
        return Err(corrupt(format!("{place}: {} bytes decompressed, the header says {size}", records.len())));
    }
    if crc != 0 && crc32fast::hash(&records) != crc {
        return Err(corrupt(format!("{place}: CRC mismatch")));
    }
    let mut inner = Cursor::new(&records);
    while !inner.done() {
        next_record(&mut inner, &place)?;
    }
    Ok(())
}

fn check_attachment(body: &[u8], offset: usize) -> Result<(), ReplayError> {
    if body.len() < 4 {
        return Err(corrupt(format!("attachment at byte {offset} is too short")));
    }
    let (fields, crc) = body.split_at(body.len() - 4);
    let crc = u32::from_le_bytes(crc.try_into().expect("4 bytes"));
    if crc != 0 && crc32fast::hash(fields) != crc {
        return Err(corrupt(format!("attachment at byte {offset}: CRC mismatch")));
    }
    Ok(())
}

/// The footer's CRC covers the summary section through the footer's `summary_offset_start`.
fn check_footer(bytes: &[u8], body: &[u8], offset: usize) -> Result<(), ReplayError> {
    let mut c = Cursor::new(body);
    let summary_start = c.u64("footer")?;
    c.u64("footer")?;
    let crc = c.u32("footer")?;
    let covered_end = offset + 9 + 16;
    if summary_start == 0 || crc == 0 {
        return Ok(());
    }
    if summary_start > offset as u64 {
        return Err(corrupt(format!("footer: summary starts at byte {summary_start}, after the footer")));
    }
    if crc32fast::hash(&bytes[summary_start as usize..covered_end]) != crc {
        return Err(corrupt("summary section: CRC mismatch"));
    }
    Ok(())
}
