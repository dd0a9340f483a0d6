//! The serialized FMU state (fmi2SerializeFMUstate / fmi2DeSerializeFMUstate).
//!
//! Layout, little-endian:
//! `magic (8) | format version u32 | GUID length u16 | GUID bytes | payload length u64 | CRC-32 u32 | payload`,
//! where the payload is the bincode encoding of [`Snapshot`]. Every field is checked on the way in, so a
//! truncated, corrupted or foreign blob is reported, never trusted.
use bincode::Options;

use crate::model::Snapshot;
use crate::vars;

pub const MAGIC: [u8; 8] = *b"FMRACST\0";
/// Bump whenever `Snapshot` (or anything inside it) changes shape.
pub const FORMAT_VERSION: u32 = 6;

/// Why a blob was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BlobError(pub String);

pub fn encode(snapshot: &Snapshot) -> Vec<u8> {
    let payload = bincode::DefaultOptions::new()
        .serialize(snapshot)
        .expect("the snapshot types serialize infallibly");
    let guid = vars::guid().as_bytes();
    let mut out = Vec::with_capacity(payload.len() + guid.len() + 32);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u16).to_le_bytes());
    out.extend_from_slice(guid);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// Splits the next `n` bytes (the `what`) off `rest`; `total` is the blob's length, for the message.
fn take<'a>(rest: &mut &'a [u8], n: usize, total: usize, what: &str) -> Result<&'a [u8], BlobError> {
    if rest.len() < n {
        let at = total - rest.len();
        return Err(BlobError(format!(
            "truncated: {total} bytes end before the {what} (needs {n} bytes at offset {at})"
        )));
    }
    let (head, tail) = rest.split_at(n);
    *rest = tail;
    Ok(head)
}

fn array<const N: usize>(rest: &mut &[u8], total: usize, what: &str) -> Result<[u8; N], BlobError> {
    Ok(take(rest, N, total, what)?
        .try_into()
        .expect("take returned N bytes"))
}

pub fn decode(bytes: &[u8]) -> Result<Snapshot, BlobError> {
    let (rest, total) = (&mut &bytes[..], bytes.len());
    if array::<8>(rest, total, "magic")? != MAGIC {
        return Err(BlobError(
            "not a FunnelMRAC FMU state (wrong magic bytes)".to_string(),
        ));
    }
    let version = u32::from_le_bytes(array(rest, total, "format version")?);
    if version != FORMAT_VERSION {
        return Err(BlobError(format!(
            "format version {version}, this FMU reads version {FORMAT_VERSION}"
        )));
    }
    let guid_len = u16::from_le_bytes(array(rest, total, "GUID length")?) as usize;
    let guid = take(rest, guid_len, total, "GUID")?;
    if guid != vars::guid().as_bytes() {
        return Err(BlobError(format!(
            "saved by another FMU (GUID {}), this one is {}",
            String::from_utf8_lossy(guid),
            vars::guid()
        )));
    }
    let length = u64::from_le_bytes(array(rest, total, "payload length")?);
    let crc = u32::from_le_bytes(array(rest, total, "checksum")?);
    let remaining = rest.len() as u64;
    if length != remaining {
        return Err(BlobError(format!(
            "the header announces {length} payload bytes but {remaining} follow (truncated or padded)"
        )));
    }
    let payload = *rest;
    let actual = crc32fast::hash(payload);
    if actual != crc {
        return Err(BlobError(format!(
            "checksum mismatch (stored {crc:08x}, computed {actual:08x}): the state is corrupted"
        )));
    }
    // The limit keeps a forged length prefix inside the payload from asking for a huge allocation.
    let snapshot: Snapshot = bincode::DefaultOptions::new()
        .with_limit(payload.len() as u64)
        .deserialize(payload)
        .map_err(|e| BlobError(format!("payload does not decode: {e}")))?;
    Ok(snapshot)
}
