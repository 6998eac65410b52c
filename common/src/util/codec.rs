//! One framing for every binary file gaitmap writes (archives, engine states, checkpoints): an
//! 8-byte magic that names the format, a little-endian u32 format version, the body, and an
//! FNV-1a checksum of everything before it. A foreign, truncated or damaged file is refused
//! before a single field of it is believed.

use super::hash::Fnv1a;

/// Why bytes are not a frame of the expected format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// The magic is another format's, or the bytes are too short to hold a frame.
    #[error("it is not in this format")]
    Foreign,
    /// The checksum does not match the bytes.
    #[error("its checksum does not match (the file is corrupt or truncated)")]
    Checksum,
    /// A field runs past the end of the body.
    #[error("it is truncated")]
    Truncated,
}

/// Builds one frame: little-endian fields after the header, the checksum on [`Encoder::finish`].
pub struct Encoder {
    out: Vec<u8>,
}

impl Encoder {
    /// A frame of format `magic`, version `version`, with room for `capacity` body bytes.
    pub fn new(magic: &[u8; 8], version: u32, capacity: usize) -> Encoder {
        let mut out = Vec::with_capacity(capacity + 20);
        out.extend_from_slice(magic);
        out.extend_from_slice(&version.to_le_bytes());
        Encoder { out }
    }

    /// Appends raw bytes.
    pub fn bytes(&mut self, bytes: &[u8]) -> &mut Encoder {
        self.out.extend_from_slice(bytes);
        self
    }

    /// Appends a u32.
    pub fn u32(&mut self, v: u32) -> &mut Encoder {
        self.bytes(&v.to_le_bytes())
    }

    /// Appends a u64.
    pub fn u64(&mut self, v: u64) -> &mut Encoder {
        self.bytes(&v.to_le_bytes())
    }

    /// Appends an f64.
    pub fn f64(&mut self, v: f64) -> &mut Encoder {
        self.bytes(&v.to_le_bytes())
    }

    /// The frame, checksum last.
    pub fn finish(mut self) -> Vec<u8> {
        let checksum = Fnv1a::of(&self.out);
        self.out.extend_from_slice(&checksum.to_le_bytes());
        self.out
    }
}

/// Reads the fields of a frame whose magic and checksum were checked.
pub struct Decoder<'a> {
    body: &'a [u8],
    at: usize,
    /// The format version the frame was written with.
    pub version: u32,
}

/// Checks `bytes` as a frame of format `magic` and returns a reader positioned after the version.
pub fn open<'a>(bytes: &'a [u8], magic: &[u8; 8]) -> Result<Decoder<'a>, FrameError> {
    if bytes.len() < magic.len() + 4 + 8 || &bytes[..magic.len()] != magic {
        return Err(FrameError::Foreign);
    }
    let (body, tail) = bytes.split_at(bytes.len() - 8);
    if Fnv1a::of(body).to_le_bytes() != tail {
        return Err(FrameError::Checksum);
    }
    let at = magic.len();
    let version = u32::from_le_bytes(body[at..at + 4].try_into().expect("4 bytes"));
    Ok(Decoder {
        body,
        at: at + 4,
        version,
    })
}

impl<'a> Decoder<'a> {
    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], FrameError> {
        let end = self.at.checked_add(n).ok_or(FrameError::Truncated)?;
        let s = self.body.get(self.at..end).ok_or(FrameError::Truncated)?;
        self.at = end;
        Ok(s)
    }

    /// The next `N` bytes as an array.
    pub fn array<const N: usize>(&mut self) -> Result<[u8; N], FrameError> {
        Ok(self.take(N)?.try_into().expect("N bytes"))
    }

    /// The next u32.
    pub fn u32(&mut self) -> Result<u32, FrameError> {
        self.array().map(u32::from_le_bytes)
    }

    /// The next u64.
    pub fn u64(&mut self) -> Result<u64, FrameError> {
        self.array().map(u64::from_le_bytes)
    }

    /// The next f64.
    pub fn f64(&mut self) -> Result<f64, FrameError> {
        self.array().map(f64::from_le_bytes)
    }

    /// Body bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.body.len() - self.at
    }

    /// Everything not read yet.
    pub fn rest(&mut self) -> &'a [u8] {
        let s = &self.body[self.at..];
        self.at = self.body.len();
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAGIC: &[u8; 8] = b"GMTEST\0\0";

    fn frame() -> Vec<u8> {
        let mut e = Encoder::new(MAGIC, 3, 0);
        e.u64(7).f64(0.25).u32(9).bytes(b"xy");
        e.finish()
    }

    #[test]
    fn fields_come_back_in_order_with_the_version() {
        let bytes = frame();
        let mut d = open(&bytes, MAGIC).unwrap();
        assert_eq!(d.version, 3);
        assert_eq!(d.u64(), Ok(7));
        assert_eq!(d.f64(), Ok(0.25));
        assert_eq!(d.u32(), Ok(9));
        assert_eq!(d.remaining(), 2);
        assert_eq!(d.rest(), b"xy");
        assert_eq!(d.u32(), Err(FrameError::Truncated));
    }

    #[test]
    fn foreign_damaged_and_short_frames_are_refused() {
        let bytes = frame();
        assert_eq!(open(&bytes, b"GMOTHER\0").err(), Some(FrameError::Foreign));
        assert_eq!(open(&bytes[..10], MAGIC).err(), Some(FrameError::Foreign));
        let mut damaged = bytes.clone();
        damaged[14] ^= 1;
        assert_eq!(open(&damaged, MAGIC).err(), Some(FrameError::Checksum));
        assert_eq!(
            open(&bytes[..bytes.len() - 1], MAGIC).err(),
            Some(FrameError::Checksum)
        );
    }
}
