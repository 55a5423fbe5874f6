//! FMU states: an instance's complete state as bytes, with a version and a CRC-32, so a master can roll back or carry a state to a fresh instance.

use serde::{Deserialize, Serialize};

use super::instance::Params;

/// Opens every serialized state.
const MAGIC: &[u8; 8] = b"TDFMUST\0";
/// Layout version; a state of another version is refused rather than misread.
/// 2: the model's bytes carry its fidelity level. 4: a coupling books each of its buffers.
const VERSION: u32 = 4;
/// Marks a live [`FmuState`], to refuse a pointer that is not one of ours (or was freed).
pub(crate) const LIVE: u64 = 0x5444_5354_4154_4531;

/// What a state holds: the instance's data and the model's bytes (a DEM world included).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Snapshot {
    /// GUID of the model that wrote it.
    pub guid: String,
    /// The instance's state bit.
    pub state: u32,
    pub params: Params,
    pub built_for: Option<Params>,
    pub inputs: [f64; 13],
    pub rates: [f64; 13],
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub time: f64,
    pub last_successful: f64,
    /// [`crate::fidelity::Model::save`] (tagged with its level), once the scene is built.
    pub model: Option<Vec<u8>>,
}

/// An FMU state as the importer holds it (an `fmi2FMUstate` points to one).
#[repr(C)]
pub struct FmuState {
    pub(crate) live: u64,
    /// The serialized snapshot, see [`encode`].
    pub(crate) bytes: Vec<u8>,
}

/// Serializes: magic, version (u32 LE), CRC-32 of the payload (u32 LE), postcard payload.
pub(crate) fn encode(s: &Snapshot) -> Vec<u8> {
    let payload = postcard::to_allocvec(s).expect("FMU state serializes");
    let mut out = Vec::with_capacity(payload.len() + 16);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// Reads bytes written by [`encode`], refusing anything damaged, foreign, of another layout
/// version or of another model (GUID), with a message that says which.
pub(crate) fn decode(bytes: &[u8], guid: &str) -> Result<Snapshot, String> {
    if bytes.len() < 16 || &bytes[..8] != MAGIC {
        return Err(format!(
            "not a Touchdown FMU state ({} bytes without the TDFMUST header)",
            bytes.len()
        ));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    if version != VERSION {
        return Err(format!(
            "FMU state layout version {version}; this FMU reads version {VERSION}"
        ));
    }
    let crc = u32::from_le_bytes(bytes[12..16].try_into().unwrap());
    let actual = crc32fast::hash(&bytes[16..]);
    if actual != crc {
        return Err(format!(
            "FMU state is corrupt: CRC-32 {actual:08x}, header says {crc:08x}"
        ));
    }
    let s: Snapshot = postcard::from_bytes(&bytes[16..])
        .map_err(|e| format!("FMU state payload unreadable: {e}"))?;
    if s.guid != guid {
        return Err(format!(
            "FMU state was written by the model {} and this is {guid}",
            s.guid
        ));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap() -> Snapshot {
        Snapshot {
            guid: "{g}".into(),
            state: 8,
            params: Params::default(),
            built_for: None,
            inputs: [0.5; 13],
            rates: [0.0; 13],
            start_time: 0.0,
            stop_time: Some(1.0),
            time: 0.25,
            last_successful: 0.25,
            model: Some(vec![1, 2, 3]),
        }
    }

    #[test]
    fn round_trip_and_every_refusal_names_its_cause() {
        let b = encode(&snap());
        let s = decode(&b, "{g}").unwrap();
        assert_eq!(s.time, 0.25);
        assert_eq!(s.model, Some(vec![1, 2, 3]));
        let mut bad = b.clone();
        let k = bad.len() - 1;
        bad[k] ^= 0x40;
        assert!(decode(&bad, "{g}").unwrap_err().contains("corrupt"));
        let mut v = b.clone();
        v[8] = 9;
        assert!(decode(&v, "{g}").unwrap_err().contains("version 9"));
        assert!(decode(&b[..10], "{g}")
            .unwrap_err()
            .contains("not a Touchdown"));
        assert!(decode(&b, "{other}").unwrap_err().contains("model"));
    }
}
