//! ROS 2's wire format: OMG CDR (XCDR1) with its four-byte encapsulation header, as rmw writes
//! it. Primitives are aligned to their own size, counted from the byte after the header; strings
//! are a `u32` length (with the closing NUL) and the bytes; sequences a `u32` count and the items.

/// Reads one CDR message; every read says what it was reading when the bytes ran out.
pub struct Reader<'a> {
    body: &'a [u8],
    at: usize,
    little: bool,
}

/// The most items a sequence in one message may claim: far more than any pose message has, few
/// enough that a corrupt count cannot ask for gigabytes.
const MAX_ITEMS: usize = 1 << 26;

impl<'a> Reader<'a> {
    /// A reader after the encapsulation header (plain CDR, either byte order).
    pub fn new(bytes: &'a [u8]) -> Result<Self, String> {
        let Some((header, body)) = bytes.split_first_chunk::<4>() else {
            return Err(format!(
                "{} bytes: shorter than CDR's 4-byte header",
                bytes.len()
            ));
        };
        let little = match [header[0], header[1]] {
            [0, 0] => false,
            [0, 1] => true,
            [a, b] => {
                return Err(format!(
                    "encapsulation {a:#04x} {b:#04x} is not plain CDR (0x00 0x00 or 0x00 0x01)"
                ));
            }
        };
        Ok(Reader {
            body,
            at: 0,
            little,
        })
    }

    fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N], String> {
        self.at = self.at.next_multiple_of(N);
        let bytes = self
            .body
            .get(self.at..self.at + N)
            .ok_or_else(|| format!("it ends inside {what} (byte {})", self.at + 4))?;
        self.at += N;
        let mut out = [0; N];
        out.copy_from_slice(bytes);
        if !self.little {
            out.reverse();
        }
        Ok(out)
    }

    pub fn u32(&mut self, what: &str) -> Result<u32, String> {
        self.take::<4>(what).map(u32::from_le_bytes)
    }

    pub fn i32(&mut self, what: &str) -> Result<i32, String> {
        self.take::<4>(what).map(i32::from_le_bytes)
    }

    pub fn f32(&mut self, what: &str) -> Result<f32, String> {
        self.take::<4>(what).map(f32::from_le_bytes)
    }

    pub fn f64(&mut self, what: &str) -> Result<f64, String> {
        self.take::<8>(what).map(f64::from_le_bytes)
    }

    /// A sequence's item count, checked against the bytes left (each item is at least
    /// `item_bytes` long).
    pub fn count(&mut self, what: &str, item_bytes: usize) -> Result<usize, String> {
        let n = self.u32(what)? as usize;
        let left = self.body.len().saturating_sub(self.at);
        if n > MAX_ITEMS || n.saturating_mul(item_bytes.max(1)) > left {
            return Err(format!(
                "{what} claims {n} items, more than the {left} bytes left hold"
            ));
        }
        Ok(n)
    }

    pub fn string(&mut self, what: &str) -> Result<String, String> {
        let bytes = self.bytes(what)?;
        let text = bytes.strip_suffix(&[0]).unwrap_or(bytes);
        String::from_utf8(text.to_vec()).map_err(|_| format!("{what} is not UTF-8"))
    }

    /// An `int8[]` / `uint8[]`.
    pub fn bytes(&mut self, what: &str) -> Result<&'a [u8], String> {
        let n = self.count(what, 1)?;
        let bytes = &self.body[self.at..self.at + n];
        self.at += n;
        Ok(bytes)
    }
}

/// Writes one little-endian CDR message, header first.
pub struct Writer {
    bytes: Vec<u8>,
}

impl Default for Writer {
    fn default() -> Self {
        Writer {
            bytes: vec![0, 1, 0, 0],
        }
    }
}

impl Writer {
    fn align(&mut self, n: usize) {
        let body = self.bytes.len() - 4;
        self.bytes.resize(4 + body.next_multiple_of(n), 0);
    }

    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    pub fn f32(&mut self, v: f32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    pub fn string(&mut self, text: &str) {
        self.u32(text.len() as u32 + 1);
        self.bytes.extend_from_slice(text.as_bytes());
        self.bytes.push(0);
    }

    /// An `int8[]` / `uint8[]`.
    pub fn bytes(&mut self, items: &[u8]) {
        self.u32(items.len() as u32);
        self.bytes.extend_from_slice(items);
    }

    pub fn finish(self) -> Vec<u8> {
        self.bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aligns_from_after_the_header_and_reads_back() {
        let mut w = Writer::default();
        w.string("map");
        w.f64(1.5);
        w.u32(7);
        let bytes = w.finish();
        // header 4, length 4, "map\0" 4 → the f64 starts at body offset 8 (no padding needed).
        assert_eq!(bytes.len(), 4 + 8 + 8 + 4);
        let mut r = Reader::new(&bytes).unwrap();
        assert_eq!(r.string("s").unwrap(), "map");
        assert_eq!(r.f64("x").unwrap(), 1.5);
        assert_eq!(r.u32("n").unwrap(), 7);
        assert!(r.u32("more").unwrap_err().contains("ends inside more"));
    }

    #[test]
    fn big_endian_and_bad_headers() {
        let mut bytes = vec![0, 0, 0, 0];
        bytes.extend_from_slice(&2.0f64.to_be_bytes());
        assert_eq!(Reader::new(&bytes).unwrap().f64("x").unwrap(), 2.0);
        assert!(Reader::new(&[0, 7, 0, 0]).is_err());
        assert!(Reader::new(&[0]).is_err());
        let huge = [0, 1, 0, 0, 0xff, 0xff, 0xff, 0x7f];
        assert!(Reader::new(&huge).unwrap().string("frame").is_err());
    }
}
