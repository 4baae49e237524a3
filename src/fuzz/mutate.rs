//! Mutations: byte-level ones, and ones that know the formats Kiln reads.
//!
//! Every choice is drawn through `arbitrary::Unstructured` from bytes of a seeded xoshiro
//! generator, so a run is reproduced by its seed. Format-aware mutations: dictionary tokens
//! inserted at line starts or anywhere, numbers in text replaced by edge values (0, -1, NaN, 1e309,
//! 2³¹, 2³²−1), and a `.glb`'s header and chunk lengths made consistent again after a mutation,
//! so the parser gets past its length checks to the JSON and the buffers.

use arbitrary::Unstructured;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{Rng, SeedableRng};

use super::FuzzInput;

/// No mutated file grows past this: larger inputs only make each execution slower.
pub const MAX_FILE_BYTES: usize = 1 << 20;

const INTERESTING_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "0.5",
    "255",
    "256",
    "65535",
    "65536",
    "2147483647",
    "2147483648",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "1e38",
    "3.5e38",
    "1e309",
    "-1e309",
    "nan",
    "inf",
    "1e-45",
    "9999999",
];

const INTERESTING_U32: &[u32] =
    &[0, 1, 2, 3, 4, 0x7f, 0x80, 0xff, 0x100, 0xffff, 0x1_0000, 0x7fff_ffff, 0x8000_0000, 0xffff_ffff];

#[derive(Debug, Clone, Copy)]
enum Op {
    FlipBit,
    SetByte,
    InsertBytes,
    DeleteRange,
    DuplicateRange,
    InsertToken,
    InsertTokenAtLine,
    ReplaceNumber,
    Splice,
    Truncate,
    OverwriteU32,
    SwapLines,
}

const OPS: &[Op] = &[
    Op::FlipBit,
    Op::SetByte,
    Op::InsertBytes,
    Op::DeleteRange,
    Op::DuplicateRange,
    Op::InsertToken,
    Op::InsertTokenAtLine,
    Op::ReplaceNumber,
    Op::Splice,
    Op::Truncate,
    Op::OverwriteU32,
    Op::SwapLines,
];

pub struct Mutator {
    rng: Xoshiro256PlusPlus,
    dictionary: &'static [&'static str],
    entropy: Vec<u8>,
}

impl Mutator {
    pub fn new(seed: u64, dictionary: &'static [&'static str]) -> Self {
        Mutator { rng: Xoshiro256PlusPlus::seed_from_u64(seed), dictionary, entropy: vec![0; 1024] }
    }

    /// A fresh source of choices.
    fn refill(&mut self) {
        self.rng.fill_bytes(&mut self.entropy);
    }

    /// A number in `0..n` (0 when `n` is 0), for picking among a corpus.
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { (self.rng.next_u64() % n as u64) as usize }
    }

    /// Applies one to eight stacked mutations to `input`, splicing from `corpus` at times.
    pub fn mutate(&mut self, input: &mut FuzzInput, corpus: &[FuzzInput]) {
        self.refill();
        let entropy = std::mem::take(&mut self.entropy);
        let mut u = Unstructured::new(&entropy);
        let count = u.int_in_range(1..=8u32).unwrap_or(1);
        for _ in 0..count {
            if input.files.is_empty() {
                input.files.push(("file".into(), Vec::new()));
            }
            // Mostly the main file: it is what the loader reads first.
            let file =
                if u.ratio(3u8, 4u8).unwrap_or(true) { 0 } else { u.choose_index(input.files.len()).unwrap_or(0) };
            let donor = if corpus.is_empty() { None } else { u.choose_index(corpus.len()).ok().map(|i| &corpus[i]) };
            let op = *u.choose(OPS).unwrap_or(&Op::FlipBit);
            let bytes = &mut input.files[file].1;
            apply(op, bytes, &mut u, self.dictionary, donor);
            bytes.truncate(MAX_FILE_BYTES);
            if bytes.starts_with(b"glTF") && u.ratio(3u8, 4u8).unwrap_or(true) {
                fix_glb_lengths(bytes);
            }
        }
        self.entropy = entropy;
    }
}

fn pos(u: &mut Unstructured, len: usize) -> usize {
    if len == 0 { 0 } else { u.choose_index(len + 1).unwrap_or(0) }
}

/// A short range length, mostly small.
fn span(u: &mut Unstructured, len: usize) -> usize {
    let max = len.clamp(1, 256);
    u.int_in_range(1..=max).unwrap_or(1).min(len.max(1))
}

fn apply(op: Op, bytes: &mut Vec<u8>, u: &mut Unstructured, dictionary: &[&str], donor: Option<&FuzzInput>) {
    let len = bytes.len();
    match op {
        Op::FlipBit if len > 0 => {
            let i = pos(u, len - 1);
            bytes[i] ^= 1 << u.int_in_range(0..=7u32).unwrap_or(0);
        }
        Op::SetByte if len > 0 => {
            let i = pos(u, len - 1);
            bytes[i] = *u.choose(&[0u8, 1, 0x7f, 0x80, 0xff, b'0', b'9', b'"', b'\n', b'{']).unwrap_or(&0);
        }
        Op::InsertBytes => {
            let at = pos(u, len);
            let n = u.int_in_range(1..=16usize).unwrap_or(1);
            let new: Vec<u8> = (0..n).map(|_| u.arbitrary::<u8>().unwrap_or(0)).collect();
            bytes.splice(at..at, new);
        }
        Op::DeleteRange if len > 0 => {
            let at = pos(u, len - 1);
            let n = span(u, len - at);
            bytes.drain(at..(at + n).min(len));
        }
        Op::DuplicateRange if len > 0 => {
            let at = pos(u, len - 1);
            let n = span(u, len - at);
            let copy = bytes[at..(at + n).min(len)].to_vec();
            let to = pos(u, len);
            bytes.splice(to..to, copy);
        }
        Op::InsertToken | Op::InsertTokenAtLine if !dictionary.is_empty() => {
            let token = u.choose(dictionary).map(|t| t.as_bytes().to_vec()).unwrap_or_default();
            let mut at = pos(u, len);
            if matches!(op, Op::InsertTokenAtLine) {
                // Back to the start of the line, so a TOML table or a WGSL directive stays whole.
                while at > 0 && bytes[at - 1] != b'\n' {
                    at -= 1;
                }
            }
            bytes.splice(at..at, token);
        }
        Op::ReplaceNumber => {
            let starts: Vec<usize> = (0..len)
                .filter(|&i| bytes[i].is_ascii_digit() && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric()))
                .collect();
            if let Ok(&start) = u.choose(&starts) {
                let mut end = start;
                while end < len
                    && (bytes[end].is_ascii_digit() || matches!(bytes[end], b'.' | b'e' | b'E' | b'-' | b'+'))
                {
                    end += 1;
                }
                let with = u.choose(INTERESTING_NUMBERS).map(|s| s.as_bytes().to_vec()).unwrap_or_default();
                bytes.splice(start..end, with);
            }
        }
        Op::Splice => {
            if let Some(donor) = donor
                && let Ok(i) = u.choose_index(donor.files.len())
            {
                let other = &donor.files[i].1;
                if !other.is_empty() {
                    let from = pos(u, other.len() - 1);
                    let n = span(u, other.len() - from);
                    let piece = other[from..(from + n).min(other.len())].to_vec();
                    let at = pos(u, len);
                    let cut = if u.ratio(1u8, 2u8).unwrap_or(false) { len } else { at };
                    bytes.splice(at..cut, piece);
                }
            }
        }
        Op::Truncate if len > 0 => {
            let at = pos(u, len - 1);
            bytes.truncate(at);
        }
        Op::OverwriteU32 if len >= 4 => {
            let at = pos(u, len - 4);
            let v = *u.choose(INTERESTING_U32).unwrap_or(&0);
            let le = u.ratio(1u8, 2u8).unwrap_or(true);
            let b = if le { v.to_le_bytes() } else { v.to_be_bytes() };
            bytes[at..at + 4].copy_from_slice(&b);
        }
        Op::SwapLines => {
            let mut lines: Vec<Vec<u8>> = bytes.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
            if lines.len() >= 2 {
                let a = u.choose_index(lines.len()).unwrap_or(0);
                let b = u.choose_index(lines.len()).unwrap_or(0);
                lines.swap(a, b);
                *bytes = lines.join(&b'\n');
            }
        }
        _ => {}
    }
}

/// Makes a `.glb`'s total length and its JSON chunk's length agree with the bytes, where the
/// file still has the 20 bytes of header and first chunk header to hold them.
pub fn fix_glb_lengths(bytes: &mut [u8]) {
    if bytes.len() < 20 {
        return;
    }
    let total = bytes.len() as u32;
    bytes[8..12].copy_from_slice(&total.to_le_bytes());
    let json_len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
    if 20 + json_len > bytes.len() {
        let fixed = (bytes.len() - 20) as u32;
        bytes[12..16].copy_from_slice(&fixed.to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_makes_the_same_mutations() {
        let seed = FuzzInput::single("a.toml", b"roughness = 0.5\nmetallic = 1\n".to_vec());
        let run = |s| {
            let mut m = Mutator::new(s, &["[x]\n"]);
            let mut out = Vec::new();
            for _ in 0..50 {
                let mut i = seed.clone();
                m.mutate(&mut i, std::slice::from_ref(&seed));
                out.push(i);
            }
            out
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
        // The mutations do change the input (nearly always).
        assert!(run(7).iter().filter(|i| **i != seed).count() > 40);
    }

    #[test]
    fn glb_lengths_are_made_to_agree() {
        let mut glb = b"glTF\x02\0\0\0\xff\xff\xff\xff\xff\0\0\0JSON{}  ".to_vec();
        fix_glb_lengths(&mut glb);
        assert_eq!(u32::from_le_bytes(glb[8..12].try_into().unwrap()), 24);
        assert_eq!(u32::from_le_bytes(glb[12..16].try_into().unwrap()), 4);
    }
}
