//! FMU states as bytes: a magic, a layout version and a CRC-32 over a fixed list of little-endian numbers, so a master can roll back or carry a state to a fresh instance and a damaged one is refused.

/// Opens every serialized state.
const MAGIC: &[u8; 8] = b"LBFMUST\0";
/// Layout version; a state of another version is refused rather than misread.
const VERSION: u32 = 1;
/// Marks a live [`FmuState`], to refuse a pointer that is not one of ours (or was freed).
pub(crate) const LIVE: u64 = 0x4c42_5354_4154_4531;
/// Header: magic, version, CRC-32, GUID hash (u64).
const HEADER: usize = 8 + 4 + 4 + 8;

/// An FMU state as the importer holds it (an `fmi2FMUstate` points to one).
#[repr(C)]
pub struct FmuState {
    pub(crate) live: u64,
    pub(crate) bytes: Vec<u8>,
}

/// Serializes `state` (the instance's state bit) and `values` for the model `guid`.
pub(crate) fn encode(guid: &str, state: u32, values: &[f64]) -> Vec<u8> {
    let mut payload = Vec::with_capacity(4 + 8 * values.len());
    payload.extend_from_slice(&state.to_le_bytes());
    for x in values {
        payload.extend_from_slice(&x.to_le_bytes());
    }
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&guid_hash(guid).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// Reads bytes written by [`encode`] with `n` values, refusing anything damaged, foreign,
/// of another layout version or of another model, with a message that says which.
pub(crate) fn decode(bytes: &[u8], guid: &str, n: usize) -> Result<(u32, Vec<f64>), String> {
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err(format!(
            "not a LanderBody FMU state ({} bytes without the LBFMUST header)",
            bytes.len()
        ));
    }
    let u32_at = |k: usize| u32::from_le_bytes(bytes[k..k + 4].try_into().unwrap());
    let version = u32_at(8);
    if version != VERSION {
        return Err(format!(
            "FMU state layout version {version}; this FMU reads version {VERSION}"
        ));
    }
    let payload = &bytes[HEADER..];
    let crc = crc32fast::hash(payload);
    if crc != u32_at(12) {
        return Err(format!(
            "FMU state is corrupt: CRC-32 {crc:08x}, header says {:08x}",
            u32_at(12)
        ));
    }
    if u64::from_le_bytes(bytes[16..24].try_into().unwrap()) != guid_hash(guid) {
        return Err(format!(
            "FMU state was written by another model than {guid}"
        ));
    }
    if payload.len() != 4 + 8 * n {
        return Err(format!(
            "FMU state holds {} bytes of values, this layout {}",
            payload.len(),
            4 + 8 * n
        ));
    }
    let state = u32::from_le_bytes(payload[..4].try_into().unwrap());
    let values = payload[4..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    Ok((state, values))
}

fn guid_hash(guid: &str) -> u64 {
    guid.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_every_refusal_names_its_cause() {
        let b = encode("{g}", 8, &[0.5, -1.0, 3.0]);
        assert_eq!(decode(&b, "{g}", 3).unwrap(), (8, vec![0.5, -1.0, 3.0]));
        let mut bad = b.clone();
        let k = bad.len() - 1;
        bad[k] ^= 0x40;
        assert!(decode(&bad, "{g}", 3).unwrap_err().contains("corrupt"));
        let mut v = b.clone();
        v[8] = 9;
        assert!(decode(&v, "{g}", 3).unwrap_err().contains("version 9"));
        assert!(decode(&b[..10], "{g}", 3)
            .unwrap_err()
            .contains("not a LanderBody"));
        assert!(decode(&b, "{h}", 3).unwrap_err().contains("another model"));
        assert!(decode(&b, "{g}", 4).unwrap_err().contains("this layout"));
    }
}
