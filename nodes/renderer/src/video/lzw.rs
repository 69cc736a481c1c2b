//! GIF's LZW compression of 8-bit palette indices: codes of 9 to 12 bits, least significant
//! bit first, the table cleared when it fills. Written for our frames, where weezl's tree took
//! 2.6 ms a 512² frame: the table is a small open-addressing hash (32 KiB, in L1) keyed by
//! (prefix code, next byte), one probe per input byte.

/// Codes of 8-bit literals: 0–255, then these two, then the table's strings.
const CLEAR: u32 = 256;
const END: u32 = 257;
/// GIF codes are at most 12 bits; the encoder clears at the last one, as decoders expect.
const LAST_CODE: u32 = 4095;
const SLOTS: usize = 8192;
const EMPTY: u32 = u32::MAX;

pub struct Lzw {
    /// (prefix << 8 | byte) << 12 | code, or EMPTY.
    table: Box<[u32; SLOTS]>,
}

/// Bits packed least significant first into bytes.
struct Bits<'a> {
    out: &'a mut Vec<u8>,
    pending: u64,
    count: u32,
}

impl Bits<'_> {
    #[inline(always)]
    fn put(&mut self, code: u32, width: u32) {
        self.pending |= (code as u64) << self.count;
        self.count += width;
        if self.count >= 32 {
            self.out.extend_from_slice(&(self.pending as u32).to_le_bytes());
            self.pending >>= 32;
            self.count -= 32;
        }
    }

    fn finish(self) {
        let bytes = self.count.div_ceil(8) as usize;
        self.out.extend_from_slice(&self.pending.to_le_bytes()[..bytes]);
    }
}

impl Default for Lzw {
    fn default() -> Self {
        Lzw { table: Box::new([EMPTY; SLOTS]) }
    }
}

/// The code the table gave its newest string (END while it holds none), and the width codes go
/// out in.
struct Codes {
    next: u32,
    width: u32,
}

impl Codes {
    const START: Codes = Codes { next: END, width: 9 };

    /// Counts the code of a new string; at the last code, sends CLEAR and starts again
    /// (returns false: the table is to be emptied, not added to).
    #[inline(always)]
    fn advance(&mut self, bits: &mut Bits) -> bool {
        self.next += 1;
        if self.next == 1 << self.width {
            self.width += 1;
        }
        if self.next == LAST_CODE {
            bits.put(CLEAR, self.width);
            *self = Codes::START;
            return false;
        }
        true
    }
}

impl Lzw {
    /// Appends to `out` the minimum code size (8) and the LZW data of `indices`, as GIF's image
    /// data holds them before they are cut into sub-blocks.
    pub fn encode(&mut self, indices: &[u8], out: &mut Vec<u8>) {
        out.push(8);
        let mut bits = Bits { out, pending: 0, count: 0 };
        let mut codes = Codes::START;
        bits.put(CLEAR, codes.width);
        self.table.fill(EMPTY);
        let Some((&first, rest)) = indices.split_first() else {
            bits.put(END, codes.width);
            return bits.finish();
        };
        let mut code = first as u32;
        for &byte in rest {
            let key = (code << 8) | byte as u32;
            let mut slot = (key.wrapping_mul(0x9E37_79B1) >> 19) as usize;
            let known = loop {
                let entry = self.table[slot];
                if entry == EMPTY {
                    break None;
                }
                if entry >> 12 == key {
                    break Some(entry & 0xFFF);
                }
                slot = (slot + 1) % SLOTS;
            };
            if let Some(longer) = known {
                code = longer;
                continue;
            }
            // The string so far is in the table and one byte longer is not: its code goes out
            // and the longer string gets the next code.
            bits.put(code, codes.width);
            code = byte as u32;
            if codes.advance(&mut bits) {
                self.table[slot] = (key << 12) | codes.next;
            } else {
                self.table.fill(EMPTY);
            }
        }
        bits.put(code, codes.width);
        // The decoder counts a code for the last string too, which may widen the end code.
        codes.advance(&mut bits);
        bits.put(END, codes.width);
        bits.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Our data, decoded by weezl (the decoder behind the `gif` and `image` crates).
    fn round_trip(indices: &[u8]) -> Vec<u8> {
        let mut encoded = Vec::new();
        Lzw::default().encode(indices, &mut encoded);
        assert_eq!(encoded[0], 8, "minimum code size");
        let mut decoder = weezl::decode::Decoder::new(weezl::BitOrder::Lsb, 8);
        let (mut decoded, mut read, mut written) = (vec![0; indices.len() + 1], 1, 0);
        // Until it reads the end code.
        loop {
            let step = decoder.decode_bytes(&encoded[read..], &mut decoded[written..]);
            (read, written) = (read + step.consumed_in, written + step.consumed_out);
            match step.status {
                Ok(weezl::LzwStatus::Done) => break,
                Ok(weezl::LzwStatus::Ok) if step.consumed_in + step.consumed_out > 0 => continue,
                other => panic!("{other:?} after {read} of {} bytes, {written} of {} out", encoded.len(), indices.len()),
            }
        }
        assert_eq!((read, written), (encoded.len(), indices.len()));
        decoded.truncate(written);
        assert!(decoded == indices, "decoded differs from the input");
        encoded
    }

    #[test]
    fn weezl_decodes_what_it_encodes_across_table_resets_and_code_widths() {
        // Noise fills the table (4096 codes) again and again; runs make long strings; a few
        // colours, as a render has, grow codes through every width; empty and one byte are edge cases.
        let mut state = 12345u32;
        let mut noise = || {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            (state >> 16) as u8
        };
        let random: Vec<u8> = (0..200_000).map(|_| noise()).collect();
        let few: Vec<u8> = (0..300_000).map(|_| noise() % 5).collect();
        let runs: Vec<u8> = (0..300_000u32).map(|i| (i / 700 % 7) as u8).collect();
        round_trip(&random);
        round_trip(&few);
        let encoded = round_trip(&runs);
        assert!(encoded.len() < runs.len() / 50, "long runs compress: {} bytes", encoded.len());
        round_trip(&[]);
        round_trip(&[200]);
        // Every count of codes up to past the 10-bit ones, and around the table's end.
        for length in (0..1100).chain(3900..4300) {
            round_trip(&(0..length).map(|_| noise()).collect::<Vec<u8>>());
        }
    }
}
